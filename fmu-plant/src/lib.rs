//! `wmr_plant.fmu`: the robot of Peng & Shi with its DC motors, eq. (1)-(4), and the lumped
//! uncertainty of section V, as an FMI 2.0 Co-Simulation FMU. Its variables are declared once,
//! in [`PlantVars`]: the inputs and outputs here, the parameters in `wmr_model`'s
//! [`PlantParams`] (the robot block is the same declaration the controller uses).

use fmu_core::{
    Capabilities, DefaultExperiment, Model, ModelError, ModelInfo, StateVisitor, StepError,
    StepReport,
};
use fmu_decl::Declared;
use wmr_model::plant::{MAX_SUBSTEPS, Plant, PlantParams, Push, State};

/// Every variable of the plant (names are the interface contract).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct PlantVars {
    /// Right wheel actuator voltage (eq. 2, 34), held over a step
    #[var(input, unit = "V")]
    pub u1: f64,
    /// Left wheel actuator voltage (eq. 2, 34), held over a step
    #[var(input, unit = "V")]
    pub u2: f64,
    /// x coordinate of the centre of mass C (eq. 1)
    #[var(output, unit = "m")]
    pub x: f64,
    /// y coordinate of the centre of mass C (eq. 1)
    #[var(output, unit = "m")]
    pub y: f64,
    /// Heading angle, not wrapped (eq. 1)
    #[var(output, unit = "rad")]
    pub phi: f64,
    /// True linear velocity of P (validation only: not measured)
    #[var(output, unit = "m/s")]
    pub v: f64,
    /// True angular velocity (validation only: not measured)
    #[var(output, unit = "rad/s")]
    pub omega: f64,
    #[var(flatten)]
    pub params: PlantParams,
    /// Whether saturate clipped a voltage over the last step (Co-Simulation; false under Model Exchange)
    #[var(output)]
    pub saturated: bool,
    #[var(
        local,
        name = "der(x)",
        unit = "m/s",
        derivative = "x",
        description = "Time derivative of x (eq. 1)"
    )]
    #[var(
        local,
        name = "der(y)",
        unit = "m/s",
        derivative = "y",
        description = "Time derivative of y (eq. 1)"
    )]
    #[var(
        local,
        name = "der(phi)",
        unit = "rad/s",
        derivative = "phi",
        description = "Time derivative of phi (eq. 1)"
    )]
    #[var(
        local,
        name = "der(v)",
        unit = "m/s2",
        derivative = "v",
        description = "Time derivative of v (eq. 4)"
    )]
    #[var(
        local,
        name = "der(omega)",
        unit = "rad/s2",
        derivative = "omega",
        description = "Time derivative of omega (eq. 4)"
    )]
    pub der: [f64; 5],
    /// Last, so that the value references of earlier releases stay as they were.
    #[var(flatten)]
    pub push: Push,
}

impl PlantVars {
    /// The plant's parameters, the push included.
    fn plant_params(&self) -> PlantParams {
        PlantParams {
            push: self.push,
            ..self.params
        }
    }
}

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrPlant",
    model_identifier: "wmr_plant",
    description: "Nonholonomic Type (2,0) wheeled mobile robot driven by two DC motors (Peng & Shi, eq. 1-4): actuator voltages in, pose out",
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 20.0,
        step: 1e-3,
    },
    capabilities: Capabilities::ALL,
    units: wmr_model::UNITS,
    documentation: "<h2>Equations</h2>\n<p>State Y = [x, y, phi, v, omega] (Peng &amp; Shi, eq. 4):</p>\n<pre>x'     = v cos(phi) - omega d sin(phi)\ny'     = v sin(phi) + omega d cos(phi)\nphi'   = omega\nv'     = f1 + a11 (u1 + u2) - a12 v\nomega' = f2 + a21 (u1 - u2) - a22 omega\n\na11 = N K_T / (R_a m r)           a12 = 2 N^2 K_T K_b / (R_a m r^2)\na21 = N K_T R / (R_a (I - m d^2) r)  a22 = 2 N^2 K_T K_b R^2 / (R_a (I - m d^2) r^2)\nf_i = c_v vel_i + c_c sign(vel_i) + A_d sin(w_d t) + push_i,  vel = (v, omega),  push = (push_v, push_omega),  sign(0) = 0</pre>\n<p>The voltages are held over a communication step (zero-order hold). A step of any length is integrated with classical RK4 in equal sub-steps no longer than <code>internal_step</code>. Outputs depend on no input (no direct feedthrough). Parameters are validated at fmi2ExitInitializationMode (m, I - m d^2, r, R, N, K_T, R_a &gt; 0; d, K_b &gt;= 0; all finite).</p>\n<h2>Tunable parameters</h2>\n<p>The payload (<code>m</code>, <code>I</code>), the uncertainty (<code>c_v</code>, <code>c_c</code>, <code>A_d</code>, <code>w_d</code>), the push (<code>push_v</code>, <code>push_omega</code>), <code>saturate</code> and <code>u_max</code> may be set between steps (in Event Mode under Model Exchange). They act from the next step on, are checked by the same rules (a refused value is an error and changes nothing), and are part of the FMU state.</p>",
    resources: &[],
};

/// The plant as an FMI model.
#[derive(Debug, Clone)]
pub struct WmrPlant {
    plant: Plant,
    /// Whether the last step's voltages were clipped.
    saturated: bool,
}

impl Model for WmrPlant {
    type Vars = PlantVars;
    // 3: the record is the plant's visit of its fields (no length before the state).
    const STATE_VERSION: u32 = 3;

    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(vars: &PlantVars, start_time: f64) -> Result<Self, ModelError> {
        Plant::new(vars.plant_params(), start_time)
            .map(|plant| Self {
                plant,
                saturated: false,
            })
            .map_err(ModelError::new)
    }

    fn retune(&mut self, vars: &PlantVars) -> Result<(), ModelError> {
        self.plant
            .retune(vars.plant_params())
            .map_err(ModelError::new)
    }

    fn calculate(&mut self, vars: &mut PlantVars) {
        let s = self.plant.state();
        [vars.x, vars.y, vars.phi, vars.v, vars.omega] = [s[0], s[1], s[2], s[3], s[4]];
        vars.saturated = self.saturated;
    }

    fn do_step(&mut self, vars: &PlantVars, t: f64, h: f64) -> Result<StepReport, StepError> {
        if self.plant.substeps(h).is_none() {
            return Err(StepError::Rejected(format!(
                "communicationStepSize = {} s would take more than {MAX_SUBSTEPS} RK4 sub-steps of internal_step = {} s; use a shorter step or a larger internal_step",
                fmu_decl::number(h),
                fmu_decl::number(self.plant.params().internal_step)
            )));
        }
        self.plant.set_time(t);
        let u = [vars.u1, vars.u2];
        self.saturated = self.plant.saturates(u);
        self.plant.step(u, h);
        Ok(StepReport::default())
    }

    /// Model Exchange: the state [x, y, phi, v, omega] of eq. (4), integrated by the importer.
    const MODEL_EXCHANGE: bool = true;

    fn set_time(&mut self, t: f64) {
        self.plant.set_time(t);
    }

    fn continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(self.plant.state().as_slice());
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.plant.set_state(State::from_column_slice(x));
    }

    /// Eq. (1) and (4) for the present voltages (clipped when `saturate` is on).
    fn derivatives(&mut self, vars: &mut PlantVars) {
        vars.der = self.plant.rates([vars.u1, vars.u2]).into();
    }

    fn health(&self) -> Result<(), String> {
        self.plant.health().map_err(|why| {
            format!(
                "{why}: [x, y, phi, v, omega] = {:?}",
                self.plant.state().as_slice()
            )
        })
    }

    /// Time, [x, y, phi, v, omega], and whether the last step saturated.
    fn visit_state(&mut self, v: &mut dyn StateVisitor) {
        self.plant.visit_state(v);
        v.flag("saturated flag", &mut self.saturated);
    }

    /// Test feature: `internal_step` = 0.123456 panics in fmi2DoStep, 0.234567 in fmi2GetReal,
    /// 0.345678 in fmi2GetFMUstate.
    fn injected_panic(vars: &PlantVars, function: &str) -> bool {
        let at = match vars.params.internal_step {
            0.123456 => "fmi2DoStep",
            0.234567 => "fmi2GetReal",
            0.345678 => "fmi2GetFMUstate",
            _ => return false,
        };
        cfg!(feature = "panic-injection") && function == at
    }
}

#[cfg(not(feature = "idle"))]
fmi2_export::export_fmi2!(WmrPlant);
#[cfg(not(feature = "idle"))]
fmi3_export::export_fmi3!(WmrPlant);
#[cfg(feature = "idle")]
fmi2_export::export_fmi2!(fmu_core::idle::Idle<WmrPlant>);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn declaration_is_consistent_and_its_defaults_are_section_v() {
        fmu_core::declaration::check::<WmrPlant>().unwrap();
        let names: Vec<_> = PlantVars::table().iter().map(|v| v.name).collect();
        assert_eq!(
            names[..9],
            ["u1", "u2", "x", "y", "phi", "v", "omega", "m", "I"]
        );
        let p = PlantVars::default().params;
        assert_eq!(
            (p.robot.m, p.initial, p.internal_step),
            (32.0, [0.1, 0.2, 0.0, 0.0, 0.0], 2.5e-4)
        );
        p.validate().unwrap();
    }
}
