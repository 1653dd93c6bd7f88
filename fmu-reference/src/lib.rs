//! `wmr_reference.fmu`: the reference robot of eq. (13) driven by a velocity profile
//! (`wmr_model::trajectory`), as FMI 2.0 and FMI 3.0 Co-Simulation FMUs: the path that
//! `wmr_controller.fmu` follows with `reference` = 2 (its inputs x_ref, y_ref, phi_ref, v_ref,
//! omega_ref fed by this FMU's outputs). It has no inputs: every output is a function of the
//! time since the start, whatever the communication steps.

use fmu_core::{
    Capabilities, DefaultExperiment, Environment, Model, ModelError, ModelInfo, StateVisitor,
    StepError, StepReport,
};
use fmu_decl::Declared;
use wmr_model::trajectory::{
    Files, Profile, ProfileKind, ProfileParams, ReferenceRobot, Table, Waypoints,
};

/// Every variable of the reference robot (names are the interface contract).
#[derive(Debug, Clone, PartialEq, Declared)]
pub struct ReferenceVars {
    /// Reference robot x of C (eq. 13)
    #[var(output, unit = "m")]
    pub x_r: f64,
    /// Reference robot y of C (eq. 13)
    #[var(output, unit = "m")]
    pub y_r: f64,
    /// Reference robot heading (eq. 13), not wrapped
    #[var(output, unit = "rad")]
    pub phi_r: f64,
    /// Reference linear velocity v_r of the profile
    #[var(output, unit = "m/s")]
    pub v_r: f64,
    /// Reference angular velocity omega_r of the profile
    #[var(output, unit = "rad/s")]
    pub omega_r: f64,
    #[var(flatten)]
    pub params: ProfileParams,
}

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrReference",
    model_identifier: "wmr_reference",
    description: "Reference robot of a wheeled mobile robot tracking problem (Peng & Shi, eq. 13) driven by a velocity profile: constant, sinusoidal turn rate, sinusoidal speed, a table, or a smooth path through waypoints; its pose and velocities feed wmr_controller.fmu with reference = 2",
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 20.0,
        step: 1e-3,
    },
    capabilities: Capabilities::ALL,
    units: wmr_model::trajectory::UNITS,
    documentation: include_str!("documentation.html"),
    resources: &[
        (
            "speed_table.csv",
            include_bytes!("../resources/speed_table.csv"),
        ),
        (
            "aisle_lap.csv",
            include_bytes!("../resources/aisle_lap.csv"),
        ),
    ],
};

/// The text of the file a String parameter (`what`) names: a relative path is read from the
/// FMU's resources folder. An error names the parameter, the file and why it cannot be read.
fn read_file(what: &str, name: &str, env: &Environment<'_>) -> Result<String, ModelError> {
    let path = std::path::Path::new(name);
    let path = if path.is_absolute() {
        path.to_path_buf()
    } else {
        env.resources
            .ok_or_else(|| {
                ModelError::new(format!(
                    "{what} = {name:?}: a relative path is a file of the FMU's resources/, and the importer gave no resource location"
                ))
            })?
            .join(path)
    };
    std::fs::read_to_string(&path).map_err(|e| {
        ModelError::new(format!(
            "{what} = {name:?}: cannot read {}: {e}",
            path.display()
        ))
    })
}

/// The reference robot as an FMI model: the robot and the time since the start.
#[derive(Debug, Clone)]
pub struct WmrReference {
    robot: ReferenceRobot,
    t0: f64,
    t: f64,
}

impl Model for WmrReference {
    type Vars = ReferenceVars;
    const STATE_VERSION: u32 = 1;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(vars: &ReferenceVars, start_time: f64) -> Result<Self, ModelError> {
        Self::configure_in(vars, start_time, &Environment::default())
    }

    fn configure_in(
        vars: &ReferenceVars,
        start_time: f64,
        env: &Environment<'_>,
    ) -> Result<Self, ModelError> {
        let p = &vars.params;
        let mut files = Files::default();
        match p.kind {
            ProfileKind::Table => {
                let text = read_file("table", &p.table, env)?;
                files.table = Some(Table::parse(&text, &p.table).map_err(ModelError::new)?);
            }
            ProfileKind::Waypoints => {
                let text = read_file("waypoints", &p.waypoints, env)?;
                let w = Waypoints::parse(&text, &p.waypoints, p.v_cruise, p.a_max);
                files.waypoints = Some(w.map_err(ModelError::new)?);
            }
            _ => {}
        }
        let profile = Profile::new(p.clone(), files).map_err(ModelError::new)?;
        let robot = ReferenceRobot::new(profile);
        Ok(Self {
            robot,
            t0: start_time,
            t: start_time,
        })
    }

    fn calculate(&mut self, v: &mut ReferenceVars) {
        let r = self.robot.sample(self.t - self.t0);
        [v.x_r, v.y_r, v.phi_r] = r.pose;
        [v.v_r, v.omega_r] = [r.v_r, r.omega_r];
    }

    fn do_step(&mut self, _: &ReferenceVars, t: f64, h: f64) -> Result<StepReport, StepError> {
        self.t = t + h;
        Ok(StepReport::default())
    }

    fn health(&self) -> Result<(), String> {
        Ok(())
    }

    /// The start time, the time and the integration state (grid point and P there).
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        v.real("start time", &mut self.t0);
        v.real("time", &mut self.t);
        self.robot.visit_state(v);
    }
}

fmi2_export::export_fmi2!(WmrReference);
fmi3_export::export_fmi3!(WmrReference);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_is_consistent_and_its_defaults_are_section_v() {
        fmu_core::declaration::check::<WmrReference>().unwrap();
        let names: Vec<_> = ReferenceVars::table().iter().map(|v| v.name).collect();
        assert_eq!(
            names[..6],
            ["x_r", "y_r", "phi_r", "v_r", "omega_r", "profile"]
        );
        let p = ReferenceVars::default().params;
        assert_eq!([p.v_0, p.omega_0, p.d], [0.5, 1.0, 0.3]);
    }
}
