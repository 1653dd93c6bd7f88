//! `wmr_plant.fmu`: the robot of Peng & Shi with its DC motors, eq. (1)-(4), and the lumped
//! uncertainty of section V, as an FMI 2.0 Co-Simulation FMU. The variable table below drives
//! both the binary and its modelDescription.xml.

use fmi2_cs::variables::DefaultExperiment;
use fmi2_cs::{Model, ModelError, ModelInfo, StepReport, Values, Variable};
use wmr_model::RobotParams;
use wmr_model::plant::{MAX_SUBSTEPS, Plant, PlantParams, State, Uncertainty};

/// Value references of the Real variables (dense, in table order).
pub mod vr {
    pub const U1: u32 = 0;
    pub const U2: u32 = 1;
    pub const X: u32 = 2;
    pub const Y: u32 = 3;
    pub const PHI: u32 = 4;
    pub const V: u32 = 5;
    pub const OMEGA: u32 = 6;
    pub const M: u32 = 7;
    pub const I: u32 = 8;
    pub const BIG_R: u32 = 9;
    pub const R: u32 = 10;
    pub const D: u32 = 11;
    pub const N: u32 = 12;
    pub const K_T: u32 = 13;
    pub const K_B: u32 = 14;
    pub const R_A: u32 = 15;
    pub const X0: u32 = 16;
    pub const Y0: u32 = 17;
    pub const PHI0: u32 = 18;
    pub const V0: u32 = 19;
    pub const OMEGA0: u32 = 20;
    pub const C_V: u32 = 21;
    pub const C_C: u32 = 22;
    pub const A_D: u32 = 23;
    pub const W_D: u32 = 24;
    pub const INTERNAL_STEP: u32 = 25;
}

const POS: f64 = f64::MIN_POSITIVE;

/// The plant's variables (names are the interface contract).
pub static VARIABLES: [Variable; 26] = {
    use Variable as V;
    let r = RobotParams::SECTION_V;
    [
        V::input(
            "u1",
            vr::U1,
            0.0,
            Some("V"),
            "Right wheel actuator voltage (eq. 2, 34), held over a step",
        ),
        V::input(
            "u2",
            vr::U2,
            0.0,
            Some("V"),
            "Left wheel actuator voltage (eq. 2, 34), held over a step",
        ),
        V::output(
            "x",
            vr::X,
            Some("m"),
            "x coordinate of the centre of mass C (eq. 1)",
            &[],
        ),
        V::output(
            "y",
            vr::Y,
            Some("m"),
            "y coordinate of the centre of mass C (eq. 1)",
            &[],
        ),
        V::output(
            "phi",
            vr::PHI,
            Some("rad"),
            "Heading angle, not wrapped (eq. 1)",
            &[],
        ),
        V::output(
            "v",
            vr::V,
            Some("m/s"),
            "True linear velocity of P (validation only: not measured)",
            &[],
        ),
        V::output(
            "omega",
            vr::OMEGA,
            Some("rad/s"),
            "True angular velocity (validation only: not measured)",
            &[],
        ),
        V::parameter("m", vr::M, r.m, Some("kg"), "Mass of the robot").bounded(Some(POS), None),
        V::parameter(
            "I",
            vr::I,
            r.inertia,
            Some("kg.m2"),
            "Moment of inertia about C; must exceed m d^2",
        )
        .bounded(Some(POS), None),
        V::parameter(
            "R",
            vr::BIG_R,
            r.axle_half,
            Some("m"),
            "Half of the distance between the driving wheels",
        )
        .bounded(Some(POS), None),
        V::parameter("r", vr::R, r.wheel_radius, Some("m"), "Wheel radius")
            .bounded(Some(POS), None),
        V::parameter(
            "d",
            vr::D,
            r.d,
            Some("m"),
            "Distance from P (axle midpoint) to C",
        )
        .bounded(Some(0.0), None),
        V::parameter("N", vr::N, r.gear_ratio, None, "Gear ratio").bounded(Some(POS), None),
        V::parameter(
            "K_T",
            vr::K_T,
            r.k_t,
            Some("N.m/A"),
            "Motor torque constant",
        )
        .bounded(Some(POS), None),
        V::parameter("K_b", vr::K_B, r.k_b, Some("V.s/rad"), "Back-emf constant")
            .bounded(Some(0.0), None),
        V::parameter("R_a", vr::R_A, r.r_a, Some("Ohm"), "Armature resistance")
            .bounded(Some(POS), None),
        V::parameter("x0", vr::X0, 0.1, Some("m"), "Initial x"),
        V::parameter("y0", vr::Y0, 0.2, Some("m"), "Initial y"),
        V::parameter("phi0", vr::PHI0, 0.0, Some("rad"), "Initial heading"),
        V::parameter("v0", vr::V0, 0.0, Some("m/s"), "Initial linear velocity"),
        V::parameter(
            "omega0",
            vr::OMEGA0,
            0.0,
            Some("rad/s"),
            "Initial angular velocity",
        ),
        V::parameter(
            "c_v",
            vr::C_V,
            0.8,
            None,
            "Uncertainty f_i = c_v vel_i + c_c sign(vel_i) + A_d sin(w_d t): viscous coefficient (section V)",
        ),
        V::parameter(
            "c_c",
            vr::C_C,
            0.5,
            None,
            "Uncertainty: Coulomb coefficient (section V)",
        ),
        V::parameter(
            "A_d",
            vr::A_D,
            3.0,
            None,
            "Uncertainty: disturbance amplitude (section V)",
        ),
        V::parameter(
            "w_d",
            vr::W_D,
            0.01,
            Some("rad/s"),
            "Uncertainty: disturbance frequency (section V)",
        ),
        V::parameter(
            "internal_step",
            vr::INTERNAL_STEP,
            2.5e-4,
            Some("s"),
            "Longest internal RK4 step; a doStep is split into equal sub-steps no longer than this",
        )
        .bounded(Some(POS), None),
    ]
};

static INFO: ModelInfo = ModelInfo {
    model_name: "WmrPlant",
    model_identifier: "wmr_plant",
    description: "Nonholonomic Type (2,0) wheeled mobile robot driven by two DC motors (Peng & Shi, eq. 1-4): actuator voltages in, pose out",
    version: env!("CARGO_PKG_VERSION"),
    variables: &VARIABLES,
    default_experiment: DefaultExperiment {
        start: 0.0,
        stop: 20.0,
        step: 1e-3,
    },
    documentation: "<h2>Equations</h2>\n<p>State Y = [x, y, phi, v, omega] (Peng &amp; Shi, eq. 4):</p>\n<pre>x'     = v cos(phi) - omega d sin(phi)\ny'     = v sin(phi) + omega d cos(phi)\nphi'   = omega\nv'     = f1 + a11 (u1 + u2) - a12 v\nomega' = f2 + a21 (u1 - u2) - a22 omega\n\na11 = N K_T / (R_a m r)           a12 = 2 N^2 K_T K_b / (R_a m r^2)\na21 = N K_T R / (R_a (I - m d^2) r)  a22 = 2 N^2 K_T K_b R^2 / (R_a (I - m d^2) r^2)\nf_i = c_v vel_i + c_c sign(vel_i) + A_d sin(w_d t),  vel = (v, omega),  sign(0) = 0</pre>\n<p>The voltages are held over a communication step (zero-order hold). A step of any length is integrated with classical RK4 in equal sub-steps no longer than <code>internal_step</code>. Outputs depend on no input (no direct feedthrough). Parameters are validated at fmi2ExitInitializationMode (m, I - m d^2, r, R, N, K_T, R_a &gt; 0; d, K_b &gt;= 0; all finite).</p>",
};

/// The plant as an FMI model.
#[derive(Debug, Clone)]
pub struct WmrPlant {
    plant: Plant,
}

/// The nine robot parameters, which sit contiguously from `m` to `R_a` in the table in the order
/// of [`RobotParams::NAMES`] (checked by a test).
fn robot_params(v: &Values) -> RobotParams {
    let block = &v.real[vr::M as usize..=vr::R_A as usize];
    RobotParams::from_array(block.try_into().expect("m..R_a is nine values"))
}

fn params_from(v: &Values) -> PlantParams {
    let r = |i: u32| v.real[i as usize];
    PlantParams {
        robot: robot_params(v),
        uncertainty: Uncertainty {
            c_v: r(vr::C_V),
            c_c: r(vr::C_C),
            a_d: r(vr::A_D),
            w_d: r(vr::W_D),
        },
        initial: [r(vr::X0), r(vr::Y0), r(vr::PHI0), r(vr::V0), r(vr::OMEGA0)],
        internal_step: r(vr::INTERNAL_STEP),
    }
}

impl Model for WmrPlant {
    fn info() -> &'static ModelInfo {
        &INFO
    }

    fn configure(values: &Values, start_time: f64) -> Result<Self, ModelError> {
        Plant::new(params_from(values), start_time)
            .map(|plant| Self { plant })
            .map_err(ModelError::new)
    }

    fn calculate(&mut self, values: &mut Values) {
        let s = self.plant.state();
        for (i, k) in [vr::X, vr::Y, vr::PHI, vr::V, vr::OMEGA]
            .into_iter()
            .enumerate()
        {
            values.real[k as usize] = s[i];
        }
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64) -> Result<StepReport, ModelError> {
        if self.plant.substeps(h).is_none() {
            return Err(ModelError::new(format!(
                "communicationStepSize = {h} s would take more than {MAX_SUBSTEPS} RK4 sub-steps of internal_step = {} s; use a shorter step or a larger internal_step",
                self.plant.params().internal_step
            )));
        }
        self.plant.set_time(t);
        let u = [values.real[vr::U1 as usize], values.real[vr::U2 as usize]];
        self.plant.step(u, h);
        Ok(StepReport::default())
    }

    fn health(&self) -> Result<(), String> {
        if self.plant.state().iter().all(|v| v.abs() <= 1e9) {
            Ok(())
        } else {
            Err(format!(
                "the plant state {:?} is not finite or exceeds 1e9 in magnitude (diverged)",
                self.plant.state().as_slice()
            ))
        }
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        out.push(self.plant.time());
        out.extend_from_slice(self.plant.state().as_slice());
    }

    fn load_state(&mut self, s: &[f64]) -> Result<(), ModelError> {
        if s.len() != 6 || s.iter().any(|v| !v.is_finite()) {
            return Err(ModelError::new(
                "plant state must be 6 finite numbers [t, x, y, phi, v, omega]",
            ));
        }
        self.plant.set_time(s[0]);
        self.plant.set_state(State::from_column_slice(&s[1..]));
        Ok(())
    }

    fn injected_panic(values: &Values) -> bool {
        cfg!(feature = "panic-injection") && values.real[vr::INTERNAL_STEP as usize] == 0.123456
    }
}

fmi2_cs::export_fmi2!(WmrPlant);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn robot_parameters_are_contiguous_in_the_order_of_the_model() {
        assert_eq!(INFO.real_names(vr::M..=vr::R_A), RobotParams::NAMES);
    }

    #[test]
    fn table_is_consistent_and_matches_the_model_defaults() {
        INFO.check().unwrap();
        let v = Values::start(&VARIABLES);
        assert_eq!(params_from(&v), PlantParams::default());
    }

    #[test]
    fn description_is_deterministic() {
        let (a, ga) = fmi2_cs::description::model_description_xml(&INFO).unwrap();
        let (b, gb) = fmi2_cs::description::model_description_xml(&INFO).unwrap();
        assert_eq!(a, b);
        assert_eq!(ga, gb);
        assert!(a.contains("name=\"phi\""));
    }
}
