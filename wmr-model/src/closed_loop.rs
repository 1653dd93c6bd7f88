//! The closed loop of section V as an FMI master wires it: zero-order hold both ways, one
//! communication step h. At each communication point the controller shows its voltages for the
//! plant's pose at that point (held from the last step, or computed there with
//! `output_timing` = 1), the plant holds them over the step, and both advance by h.

use fmu_decl::{Declared, Kind, Value};
use wmr_system::{Literal, System};

use crate::controller::{Controller, ControllerParams, Evaluation};
use crate::plant::{Plant, PlantParams};

/// The plant and controller parameters under parameter set `name` of the closed loop's system
/// description (`systems/wmr_closed_loop.toml`: `proposed`, `ism`, `hgo`), applied by variable
/// name through the parameters' declarations, as an FMI master applies them to the FMUs.
pub fn parameter_set(name: &str) -> Result<(PlantParams, ControllerParams), String> {
    let system = System::closed_loop();
    let mut plant = PlantParams::default();
    let mut controller = ControllerParams::default();
    for b in system.bindings(name, &[])? {
        match system.components[b.component].name.as_str() {
            "plant" => apply(&mut plant, &b.name, &b.value)?,
            "controller" => apply(&mut controller, &b.name, &b.value)?,
            other => return Err(format!("the pure-Rust loop has no component {other:?}")),
        }
    }
    Ok((plant, controller))
}

/// Sets the declared variable `name` of `block` from a system file's literal.
fn apply<T: Declared>(block: &mut T, name: &str, value: &Literal) -> Result<(), String> {
    let kind = T::index_of(name)
        .map(|i| T::table()[i].kind)
        .ok_or_else(|| format!("no parameter named `{name}`"))?;
    let v = match (kind, value) {
        (Kind::Real, Literal::Real(x)) => Value::Real(*x),
        (Kind::Real, Literal::Integer(i)) => Value::Real(*i as f64),
        (Kind::Integer, Literal::Integer(i)) => {
            Value::Integer(i32::try_from(*i).map_err(|e| format!("`{name}`: {e}"))?)
        }
        (Kind::Boolean, Literal::Boolean(b)) => Value::Boolean(*b),
        (Kind::String, Literal::String(s)) => Value::String(s),
        _ => return Err(format!("`{name}` = {value}: not a {} value", kind.name())),
    };
    block.set_named(name, v)
}

/// One communication point of the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub t: f64,
    /// Plant state [x, y, phi, v, omega].
    pub plant: [f64; 5],
    pub controller: Evaluation,
}

/// Runs the loop from t = 0 to `stop` with communication step `h`; samples every point,
/// including t = 0 and the last one. `Err`: a parameter refused, or the loop diverged.
pub fn run(
    plant: PlantParams,
    controller: ControllerParams,
    h: f64,
    stop: f64,
) -> Result<Vec<Sample>, String> {
    let n = (stop / h).round() as usize;
    let times: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
    run_points(plant, controller, &times, &vec![h; n])
}

/// The loop over the communication points `times` (from `times[0]`) with the step sizes `hs`
/// (`hs[k]` from `times[k]`; one fewer than `times`), exactly as a master drives the FMUs: each
/// model is told the communication point before it steps.
pub fn run_points(
    plant: PlantParams,
    controller: ControllerParams,
    times: &[f64],
    hs: &[f64],
) -> Result<Vec<Sample>, String> {
    assert_eq!(hs.len() + 1, times.len(), "one step size per interval");
    let t0 = times[0];
    let mut plant = Plant::new(plant, t0).map_err(|e| e.to_string())?;
    let mut ctrl = Controller::new(controller, t0, plant.pose()).map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(times.len());
    for (k, &t) in times.iter().enumerate() {
        let pose = plant.pose();
        let (ev, _) = ctrl.outputs(pose);
        let s = plant.state();
        out.push(Sample {
            t,
            plant: [s[0], s[1], s[2], s[3], s[4]],
            controller: ev,
        });
        let Some(&h) = hs.get(k) else { break };
        ctrl.advance(t, pose, h)
            .map_err(|why| format!("step from t = {t}: {why}"))?;
        plant.set_time(t);
        plant.step(ev.u, h);
    }
    Ok(out)
}

/// The continuous-time loop the paper analyses: the plant (4) and the continuous-time
/// controller ([`Controller::continuous`]) integrated together by RK4 at the fixed step `h`
/// from t = 0 to `stop`, the voltages (34) evaluated for the pose at every stage (no hold);
/// samples every step. `Err`: a parameter refused, or a state diverged.
pub fn run_continuous(
    plant: PlantParams,
    controller: ControllerParams,
    h: f64,
    stop: f64,
) -> Result<Vec<Sample>, String> {
    use crate::controller::CONTINUOUS_LEN;
    let mut plant = Plant::new(plant, 0.0).map_err(|e| e.to_string())?;
    let input = controller.reference.sample(0.0, controller.robot.d);
    let mut ctrl =
        Controller::continuous(controller, 0.0, plant.pose(), input).map_err(|e| e.to_string())?;
    const N: usize = 5 + CONTINUOUS_LEN;
    let mut x = vec![0.0; N];
    x[..5].copy_from_slice(plant.state().as_slice());
    ctrl.write_continuous_states((&mut x[5..]).try_into().expect("controller states"));
    let mut rk = crate::ode::Rk4::new(N);
    // Both models at time `t` with the states `x`: the pose, and the voltages (34) for it.
    let load = |plant: &mut Plant, ctrl: &mut Controller, t: f64, x: &[f64]| {
        plant.set_time(t);
        plant.set_state(crate::plant::State::from_column_slice(&x[..5]));
        ctrl.set_time(t);
        ctrl.set_continuous_states(x[5..].try_into().expect("controller states"));
        let pose = plant.pose();
        (pose, ctrl.outputs(pose).0)
    };
    let n = (stop / h).round() as usize;
    let mut out = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let t = k as f64 * h;
        let (_, controller) = load(&mut plant, &mut ctrl, t, &x);
        out.push(Sample {
            t,
            plant: [x[0], x[1], x[2], x[3], x[4]],
            controller,
        });
        if k == n {
            break;
        }
        rk.step(t, &mut x, h, |t, x, dx| {
            let (pose, ev) = load(&mut plant, &mut ctrl, t, x);
            plant.health()?;
            ctrl.health()?;
            dx[..5].copy_from_slice(plant.rates(ev.u).as_slice());
            ctrl.derivatives(pose, (&mut dx[5..]).try_into().expect("controller states"));
            Ok::<(), &'static str>(())
        })
        .map_err(|why| format!("step from t = {t}: {why}"))?;
    }
    Ok(out)
}
