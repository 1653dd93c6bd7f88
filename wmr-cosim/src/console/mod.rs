//! `wmr-cosim --serve [ADDR]`: the bench console, a local web page over one run at a time.
//!
//! The page (web/: index.html, app.js, app.css, and uPlot from the npm registry, installed by
//! scripts/setup into web/node_modules) chooses a system of the systems folder, a parameter set
//! and a scenario of the scenarios folder. It runs the loop in real time, at a speed factor or
//! free, plots it as it goes, and sends the actions of a scenario file (override, bias, reset),
//! pause, resume and stop. The run is on a thread of its own ([`bench`]), and samples reach the
//! pages through a broadcast channel whose send never blocks: a slow, frozen or closed page
//! costs the run nothing.
//!
//! What it lets in:
//! - it listens on loopback unless an address is given;
//! - a request whose Host is not this server's is refused (a DNS name rebound to 127.0.0.1 does
//!   not reach it);
//! - a WebSocket whose Origin is not this server's page is refused, so a web page the engineer
//!   happens to visit cannot drive the bench;
//! - files come only from the systems, scenarios and web folders and a run's output folder,
//!   each by a name this server listed, never by a path from the page;
//! - every action is checked as a scenario's event is, the FMU's own rules included.

mod bench;
mod commands;

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use axum::Router;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path as UrlPath, Request, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use wmr_system::System;

use crate::scenario::Event;
use crate::{Fmu, UsageError};
use bench::{Command, Frames};

/// The folders the console reads and writes, and nothing else.
#[derive(Debug, Clone)]
pub struct Roots {
    pub systems: PathBuf,
    pub scenarios: PathBuf,
    pub fmu_dir: PathBuf,
    pub web: PathBuf,
    /// Each run writes `<out>/<run id>/`.
    pub out: PathBuf,
}

/// The files a run writes, the only names `/runs/<id>/<file>` serves.
const RUN_FILES: [(&str, &str); 3] = [
    ("signals.csv", "text/csv"),
    ("metrics.json", "application/json"),
    ("actions.json", "application/json"),
];

/// The page's own files: (URL, file under the web folder, type).
const ASSETS: [(&str, &str, &str); 5] = [
    ("/", "index.html", "text/html; charset=utf-8"),
    ("/app.js", "app.js", "text/javascript"),
    ("/app.css", "app.css", "text/css"),
    (
        "/lib/uPlot.iife.min.js",
        "node_modules/uplot/dist/uPlot.iife.min.js",
        "text/javascript",
    ),
    (
        "/lib/uPlot.min.css",
        "node_modules/uplot/dist/uPlot.min.css",
        "text/css",
    ),
];

/// A system the page may choose: its file's stem, the system and its FMUs (their descriptions
/// answer what can be modified).
struct Choice {
    system: System,
    fmus: Mutex<Vec<Fmu>>,
}

/// The run going on, for the commands of the pages.
struct Running {
    id: String,
    system: String,
    parameter_set: String,
    commands: std::sync::mpsc::Sender<Command>,
    /// The page's actions so far, for the check of the next one.
    actions: Vec<Event>,
    /// Set by the run's thread when it has ended.
    ended: Arc<AtomicBool>,
}

struct App {
    roots: Roots,
    addr: SocketAddr,
    systems: BTreeMap<String, Choice>,
    scenarios: BTreeMap<String, PathBuf>,
    catalog: serde_json::Value,
    frames: Frames,
    running: Mutex<Option<Running>>,
    /// The runs of this server: id -> output folder.
    runs: Mutex<BTreeMap<String, PathBuf>>,
    next: AtomicU64,
}

/// Serves the console on `addr` until the process ends.
pub fn serve(addr: SocketAddr, roots: Roots) -> Result<(), UsageError> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| UsageError(format!("--serve: {e}")))?;
    rt.block_on(async move {
        let listener = tokio::net::TcpListener::bind(addr)
            .await
            .map_err(|e| UsageError(format!("--serve {addr}: {e}")))?;
        let bound = listener
            .local_addr()
            .map_err(|e| UsageError(format!("--serve {addr}: {e}")))?;
        let app = Arc::new(App::new(bound, roots)?);
        // A test or a script reads the address (a port of 0 picks a free one).
        println!("console on http://{bound}/");
        let mut router = Router::new()
            .route("/api/catalog", get(catalog))
            .route("/ws", get(socket))
            .route("/runs/{id}/{file}", get(run_file));
        for (url, _, _) in ASSETS {
            router = router.route(url, get(asset));
        }
        let router = router
            .fallback(|| async { (StatusCode::NOT_FOUND, "no such page") })
            .layer(middleware::from_fn_with_state(app.clone(), same_host))
            .with_state(app);
        axum::serve(listener, router)
            .await
            .map_err(|e| UsageError(format!("--serve: {e}")))
    })
}

impl App {
    fn new(addr: SocketAddr, roots: Roots) -> Result<App, UsageError> {
        let listed = |dir: &Path, exts: &[&str]| -> Result<Vec<(String, PathBuf)>, UsageError> {
            let entries = std::fs::read_dir(dir)
                .map_err(|e| UsageError(format!("--serve: {}: {e}", dir.display())))?;
            let mut out: Vec<(String, PathBuf)> = entries
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| {
                    p.is_file()
                        && p.extension()
                            .and_then(|x| x.to_str())
                            .is_some_and(|x| exts.contains(&x))
                })
                .filter_map(|p| Some((p.file_name()?.to_str()?.to_string(), p)))
                .collect();
            out.sort();
            Ok(out)
        };
        let mut systems = BTreeMap::new();
        let mut described = Vec::new();
        for (file, path) in listed(&roots.systems, &["toml"])? {
            let name = file.trim_end_matches(".toml").to_string();
            let text = std::fs::read_to_string(&path)
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
            let system = System::from_toml(&text)
                .map_err(|e| UsageError(format!("{}: {e}", path.display())))?;
            let fmus = Fmu::open_all(&system, &roots.fmu_dir)?;
            described.push(describe(&name, &system, &fmus));
            systems.insert(
                name,
                Choice {
                    system,
                    fmus: Mutex::new(fmus),
                },
            );
        }
        let mut scenarios = BTreeMap::new();
        let mut listed_scenarios = Vec::new();
        for (file, path) in listed(&roots.scenarios, &["json", "yml", "yaml"])? {
            let text = std::fs::read_to_string(&path).unwrap_or_default();
            let raw: Option<serde_json::Value> = if file.ends_with(".json") {
                serde_json::from_str(&text).ok()
            } else {
                serde_yaml_ng::from_str(&text).ok()
            };
            let description = raw
                .as_ref()
                .and_then(|r| r["description"].as_str().map(String::from));
            listed_scenarios.push(serde_json::json!({ "name": file, "description": description }));
            scenarios.insert(file, path);
        }
        let (live, _) = tokio::sync::broadcast::channel(256);
        Ok(App {
            catalog: serde_json::json!({ "systems": described, "scenarios": listed_scenarios }),
            roots,
            addr,
            systems,
            scenarios,
            frames: Frames {
                live,
                history: Arc::new(Mutex::new(Vec::new())),
            },
            running: Mutex::new(None),
            runs: Mutex::new(BTreeMap::new()),
            next: AtomicU64::new(1),
        })
    }

    /// Whether `host` (a Host header) names this server: its address, or for a loopback one
    /// also `localhost`, with its port.
    fn is_own_host(&self, host: &str) -> bool {
        let port = self.addr.port();
        let ip = self.addr.ip();
        let mut own = vec![format!("{}:{port}", SocketAddr::new(ip, port).ip())];
        if let SocketAddr::V6(_) = self.addr {
            own.push(format!("[{ip}]:{port}"));
        }
        if ip.is_loopback() {
            own.extend([
                format!("localhost:{port}"),
                format!("127.0.0.1:{port}"),
                format!("[::1]:{port}"),
            ]);
        }
        if ip.is_unspecified() {
            // Listening on every address: any name of this machine, on this port.
            return host
                .rsplit_once(':')
                .is_some_and(|(_, p)| p == port.to_string());
        }
        own.iter().any(|o| o == host)
    }
}

/// Per system: its parameter sets and, per component, what an action may modify (inputs and
/// tunable parameters, with their types, ranges and start values).
fn describe(name: &str, system: &System, fmus: &[Fmu]) -> serde_json::Value {
    use model_description::VariableKind;
    let components: Vec<serde_json::Value> = system
        .components
        .iter()
        .zip(fmus)
        .map(|(c, f)| {
            let variables: Vec<serde_json::Value> = f
                .md
                .model_variables
                .variables
                .iter()
                .filter(|v| {
                    v.causality == "input"
                        || (v.causality == "parameter" && v.variability == "tunable")
                })
                .filter_map(|v| {
                    let (kind, min, max, start) = match &v.kind {
                        VariableKind::Real(r) => ("Real", r.min, r.max, r.start.map(|x| x.into())),
                        VariableKind::Integer(i) => (
                            "Integer",
                            i.min.map(f64::from),
                            i.max.map(f64::from),
                            i.start.map(|x| x.into()),
                        ),
                        VariableKind::Boolean(b) => {
                            ("Boolean", None, None, b.start.map(serde_json::Value::from))
                        }
                        VariableKind::String(_) => return None,
                    };
                    Some(serde_json::json!({
                        "name": v.name, "causality": v.causality, "type": kind,
                        "min": min, "max": max, "start": start, "description": v.description,
                    }))
                })
                .collect();
            serde_json::json!({ "name": c.name, "fmu": c.fmu, "variables": variables })
        })
        .collect();
    serde_json::json!({
        "name": name,
        "description": system.description,
        "parameter_sets": system.parameter_sets.iter().map(|p| &p.name).collect::<Vec<_>>(),
        "step": system.experiment.step,
        "stop": system.experiment.stop,
        "components": components,
    })
}

/// Every request: its Host must be this server's.
async fn same_host(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    let host = req
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .unwrap_or("");
    if !app.is_own_host(host) {
        return (
            StatusCode::FORBIDDEN,
            format!(
                "this console answers to {}, not to the host {host:?}",
                app.addr
            ),
        )
            .into_response();
    }
    next.run(req).await
}

async fn catalog(State(app): State<Arc<App>>) -> Response {
    axum::Json(app.catalog.clone()).into_response()
}

/// The page's own files, each a fixed URL for a fixed file of the web folder.
async fn asset(State(app): State<Arc<App>>, uri: axum::http::Uri) -> Response {
    let Some((_, file, kind)) = ASSETS.iter().find(|(url, _, _)| *url == uri.path()) else {
        return (StatusCode::NOT_FOUND, "no such page").into_response();
    };
    match std::fs::read(app.roots.web.join(file)) {
        Ok(bytes) => ([(header::CONTENT_TYPE, *kind)], bytes).into_response(),
        Err(e) => (
            StatusCode::INTERNAL_SERVER_ERROR,
            format!(
                "{}: {e} (scripts/setup installs the page's libraries)",
                app.roots.web.join(file).display()
            ),
        )
            .into_response(),
    }
}

/// A file of a run of this server: the run by its id, the file by one of [`RUN_FILES`].
async fn run_file(
    State(app): State<Arc<App>>,
    UrlPath((id, file)): UrlPath<(String, String)>,
) -> Response {
    let Some((_, kind)) = RUN_FILES.iter().find(|(f, _)| *f == file) else {
        return (StatusCode::NOT_FOUND, format!("a run has no file {file:?}")).into_response();
    };
    let dir = app.runs.lock().ok().and_then(|r| r.get(&id).cloned());
    let Some(dir) = dir else {
        return (
            StatusCode::NOT_FOUND,
            format!("no run {id:?} on this console"),
        )
            .into_response();
    };
    match std::fs::read(dir.join(&file)) {
        Ok(bytes) => (
            [
                (header::CONTENT_TYPE, HeaderValue::from_static(kind)),
                (
                    header::CONTENT_DISPOSITION,
                    HeaderValue::from_str(&format!("attachment; filename=\"{id}-{file}\""))
                        .unwrap_or(HeaderValue::from_static("attachment")),
                ),
            ],
            bytes,
        )
            .into_response(),
        Err(_) => (
            StatusCode::NOT_FOUND,
            format!("run {id} has written no {file} yet"),
        )
            .into_response(),
    }
}

/// The WebSocket of a page: refused unless its Origin is this server's page.
async fn socket(State(app): State<Arc<App>>, headers: HeaderMap, ws: WebSocketUpgrade) -> Response {
    if let Some(origin) = headers.get(header::ORIGIN) {
        let origin = origin.to_str().unwrap_or("");
        let own = origin
            .strip_prefix("http://")
            .is_some_and(|host| app.is_own_host(host));
        if !own {
            return (
                StatusCode::FORBIDDEN,
                format!(
                    "a WebSocket from {origin:?}: only this console's own page may drive the bench"
                ),
            )
                .into_response();
        }
    }
    ws.on_upgrade(move |s| page(app, s))
}

/// One page's connection: the catalog and the run so far first, then the run's frames as they
/// come (a page that falls behind skips what it missed) and the page's commands.
async fn page(app: Arc<App>, mut ws: WebSocket) {
    let mut frames = app.frames.live.subscribe();
    let running = app.running.lock().ok().and_then(|r| {
        r.as_ref()
            .filter(|r| !r.ended.load(Ordering::Acquire))
            .map(|r| r.id.clone())
    });
    let hello = serde_json::json!({ "type": "hello", "catalog": app.catalog, "running": running });
    if ws
        .send(Message::Text(hello.to_string().into()))
        .await
        .is_err()
    {
        return;
    }
    let past: Vec<Arc<str>> = app
        .frames
        .history
        .lock()
        .map(|h| h.clone())
        .unwrap_or_default();
    for frame in past {
        if ws.send(Message::Text(frame.as_ref().into())).await.is_err() {
            return;
        }
    }
    loop {
        tokio::select! {
            msg = ws.recv() => {
                let Some(Ok(msg)) = msg else { return };
                let Message::Text(text) = msg else { continue };
                let answer = match commands::command(&app, text.as_str()).await {
                    Ok(Some(a)) => a,
                    Ok(None) => continue,
                    Err(e) => serde_json::json!({ "type": "error", "message": e.0 }),
                };
                if ws.send(Message::Text(answer.to_string().into())).await.is_err() {
                    return;
                }
            }
            frame = frames.recv() => match frame {
                Ok(f) => {
                    if ws.send(Message::Text(f.as_ref().into())).await.is_err() {
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Lagged(n)) => {
                    let note = serde_json::json!({ "type": "skipped", "frames": n });
                    if ws.send(Message::Text(note.to_string().into())).await.is_err() {
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Closed) => return,
            }
        }
    }
}
