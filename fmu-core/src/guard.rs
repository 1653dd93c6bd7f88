//! The guard of every entry point of an instance: whether a function may be called now (the
//! state table of [`crate::states`] and the instance's interface), what returning a status does
//! to the state, and the panic barrier's and the test feature's faults.

use crate::instance::Instance;
use crate::model::Model;
use crate::states::{FmiState, Function};
use crate::status::Status;
use FmiState::*;

impl<M: Model> Instance<M> {
    /// What returning `status` to the importer does to the instance's state: an Error moves it
    /// to the state its FMI version names ([`Version::state_after_error`]: Terminated under FMI
    /// 3.0, none under FMI 2.0). Values are left as the refused call found them. Every C entry
    /// point that takes an instance passes its status through here.
    pub fn returned(&mut self, status: Status) -> Status {
        if status != Status::Error || self.state == Fatal {
            return status;
        }
        if let Some(next) = self.version.state_after_error()
            && next != self.state
        {
            self.state = next;
            self.event(&format!(
                "{}Error returned: the instance is now in state {} ({}); {} or {} goes on",
                self.version.prefix(),
                next.name_in(self.version),
                "FMI 3.0 section 2.3.1",
                self.name(Function::Reset),
                self.name(Function::SetFMUstate),
            ));
        }
        status
    }

    /// Err(Error) with "illegal call sequence" unless the table allows `f` in this state (and
    /// `f` belongs to the instance's interface).
    pub fn require(&mut self, f: Function) -> Result<(), Status> {
        if let Some(i) = f.interface()
            && i != self.interface
        {
            let why = format!(
                "illegal call: a {} function, and this instance was instantiated for {}",
                i.name(),
                self.interface.name()
            );
            return Err(self.fail(Status::Error, self.name(f), &why));
        }
        self.require_in(f.allowed_in(self.version), self.name(f))
    }

    /// [`Instance::require`] for a function `name` allowed in the states `allowed`.
    pub fn require_in(&mut self, allowed: &[FmiState], name: &str) -> Result<(), Status> {
        if allowed.contains(&self.state) {
            return Ok(());
        }
        let v = self.version;
        let msg = if self.state == Fatal {
            format!(
                "illegal call sequence: the instance is in state Fatal after an internal error; only {}FreeInstance is allowed",
                v.prefix()
            )
        } else {
            let names: Vec<_> = allowed
                .iter()
                .filter(|s| self.interface.has(**s))
                .map(|s| s.name_in(v))
                .collect();
            let how = match v.state_after_error() {
                Some(s) if s == self.state => format!(
                    "; an instance enters {} by {} or when a call returns {}Error, and leaves it by {} or {}",
                    s.name_in(v),
                    self.name(Function::Terminate),
                    v.prefix(),
                    self.name(Function::Reset),
                    self.name(Function::SetFMUstate),
                ),
                _ => String::new(),
            };
            format!(
                "illegal call sequence: not allowed in state {} (allowed in: {}){how}",
                self.state.name_in(v),
                if names.is_empty() {
                    "none: this FMU never steps asynchronously".to_string()
                } else {
                    names.join(", ")
                }
            )
        };
        Err(self.fail(Status::Error, name, &msg))
    }

    /// The Error of `f` when the instance has no model (a call the table allows only after
    /// initialisation found none: a bug of the layer, reported, not a panic).
    pub(crate) fn no_model(&mut self, f: Function) -> Status {
        self.fail(
            Status::Error,
            self.name(f),
            "the instance has no initialised model",
        )
    }

    /// The test feature's injected fault, if the model asks for one in `f`.
    pub(crate) fn maybe_panic(&self, f: Function) {
        if M::injected_panic(&self.vars, f.name()) {
            panic!("injected fault in {} (test feature)", self.name(f));
        }
    }

    /// Called by the panic barrier: the instance becomes fatal.
    pub fn on_panic(&mut self, func: &str, message: &str) -> Status {
        self.state = Fatal;
        self.fail(
            Status::Fatal,
            func,
            &format!("internal error (panic): {message}; the instance is unusable, free it"),
        )
    }
}
