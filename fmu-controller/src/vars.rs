//! The controller's variables, declared once: the measured pose, the outputs, the parameters
//! (`wmr_model`'s [`ControllerParams`]), the reference inputs, and the continuous states of
//! Model Exchange with their derivatives.

use fmu_decl::Declared;
use wmr_model::controller::{ControllerParams, ReferenceSample, SMALL_STATES};
use wmr_model::fuzzy::{RULES5, RULES6};

// The declared state vector has the controller's layout.
const _: () = assert!(SMALL_STATES == 23 && RULES6 == 729 && RULES5 == 243);

/// Every variable of the controller (names are the interface contract).
#[derive(Debug, Clone, Copy, PartialEq, Declared)]
pub struct ControllerVars {
    /// Measured x of C (the only measurements are x, y, phi: output feedback)
    #[var(input, unit = "m")]
    pub x: f64,
    /// Measured y of C
    #[var(input, unit = "m")]
    pub y: f64,
    /// Measured heading, not wrapped
    #[var(input, unit = "rad")]
    pub phi: f64,
    /// Right wheel actuator voltage u1 = (U1 + U2)/2 (eq. 34)
    #[var(output, unit = "V", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub u1: f64,
    /// Left wheel actuator voltage u2 = (U1 - U2)/2 (eq. 34)
    #[var(output, unit = "V", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub u2: f64,
    /// Reference robot x (eq. 13) in use: internal, or the input x_ref
    #[var(output, unit = "m", depends = ["x_ref"])]
    pub x_r: f64,
    /// Reference robot y (eq. 13) in use: internal, or the input y_ref
    #[var(output, unit = "m", depends = ["y_ref"])]
    pub y_r: f64,
    /// Reference robot heading (eq. 13) in use: internal, or the input phi_ref
    #[var(output, unit = "rad", depends = ["phi_ref"])]
    pub phi_r: f64,
    /// Observer estimate of x (eq. 10; high-gain: p_x)
    #[var(output, unit = "m")]
    pub x_hat: f64,
    /// Observer estimate of y (eq. 10; high-gain: p_y)
    #[var(output, unit = "m")]
    pub y_hat: f64,
    /// Observer estimate of phi (eq. 10; high-gain: p_phi)
    #[var(output, unit = "rad")]
    pub phi_hat: f64,
    /// Observer estimate of v: z1 + l2 x_tilde (eq. 10)
    #[var(output, unit = "m/s", depends = ["x", "y", "phi"])]
    pub v_hat: f64,
    /// Observer estimate of omega: z2 + l2 phi_tilde (eq. 10)
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi"])]
    pub omega_hat: f64,
    /// Tracking error e1 (eq. 14)
    #[var(output, unit = "m", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e1: f64,
    /// Tracking error e2 (eq. 14)
    #[var(output, unit = "m", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e2: f64,
    /// Tracking error e3 = phi_r - phi (eq. 14)
    #[var(output, unit = "rad", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e3: f64,
    /// Auxiliary velocity tracking error e_theta1 = v_c - v_hat
    #[var(output, unit = "m/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e_v: f64,
    /// Auxiliary velocity tracking error e_theta2 = omega_c - omega_hat
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub e_omega: f64,
    /// Sliding variable s1 (eq. 29)
    #[var(output, depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub s1: f64,
    /// Sliding variable s2 (eq. 29)
    #[var(output, depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub s2: f64,
    /// Auxiliary linear velocity command (eq. 16)
    #[var(output, unit = "m/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub v_c: f64,
    /// Auxiliary angular velocity command (eq. 16)
    #[var(output, unit = "rad/s", depends = ["x", "y", "phi", "x_ref", "y_ref", "phi_ref", "v_ref", "omega_ref"])]
    pub omega_c: f64,
    /// Adapted robust gain d2hat_1 (eq. 33)
    #[var(output)]
    pub d2_hat1: f64,
    /// Adapted robust gain d2hat_2 (eq. 33)
    #[var(output)]
    pub d2_hat2: f64,
    /// The parameters, `reference` last.
    #[var(flatten)]
    pub params: ControllerParams,
    /// The reference robot's x (eq. 13), used with reference = 2 (declared after the
    /// parameters, so the value references of earlier releases stay as they were)
    #[var(input, unit = "m")]
    pub x_ref: f64,
    /// The reference robot's y (eq. 13), used with reference = 2
    #[var(input, unit = "m")]
    pub y_ref: f64,
    /// The reference robot's heading (eq. 13), used with reference = 2
    #[var(input, unit = "rad")]
    pub phi_ref: f64,
    /// The reference robot's linear velocity v_r (eq. 13), used with reference = 2
    #[var(input, unit = "m/s", start = 0.5)]
    pub v_ref: f64,
    /// The reference robot's angular velocity omega_r (eq. 13), used with reference = 2
    #[var(input, unit = "rad/s", start = 1.0)]
    pub omega_ref: f64,
    /// The continuous states besides the fuzzy parameters, in the model's order
    /// (`wmr_model::controller::small_state_names`, checked by a test below): Model Exchange integrates them; in Co-Simulation they read the sampled
    /// controller's states after the last step.
    #[var(
        local,
        name = "observer.x_hat",
        unit = "m",
        description = "Adaptive fuzzy observer's x_hat (eq. 10)"
    )]
    #[var(
        local,
        name = "observer.y_hat",
        unit = "m",
        description = "Adaptive fuzzy observer's y_hat (eq. 10)"
    )]
    #[var(
        local,
        name = "observer.phi_hat",
        unit = "rad",
        description = "Adaptive fuzzy observer's phi_hat (eq. 10)"
    )]
    #[var(
        local,
        name = "observer.z1",
        unit = "m/s",
        description = "Adaptive fuzzy observer's z1, v_hat = z1 + l2 x_tilde (eq. 10)"
    )]
    #[var(
        local,
        name = "observer.z2",
        unit = "rad/s",
        description = "Adaptive fuzzy observer's z2, omega_hat = z2 + l2 phi_tilde (eq. 10)"
    )]
    #[var(
        local,
        name = "sliding.integral1",
        description = "Integral of |e_theta1|^gamma1 sign(e_theta1) in s1 (eq. 29)"
    )]
    #[var(
        local,
        name = "sliding.integral2",
        description = "Integral of |e_theta2|^gamma2 sign(e_theta2) in s2 (eq. 29)"
    )]
    #[var(
        local,
        name = "robust.d2_hat1",
        description = "Adapted robust gain d2hat_1 (eq. 33)"
    )]
    #[var(
        local,
        name = "robust.d2_hat2",
        description = "Adapted robust gain d2hat_2 (eq. 33)"
    )]
    #[var(
        local,
        name = "filter.v_f",
        unit = "m/s",
        description = "Filter (57) state following v_c"
    )]
    #[var(
        local,
        name = "filter.omega_f",
        unit = "rad/s",
        description = "Filter (57) state following omega_c"
    )]
    #[var(
        local,
        name = "hgo.p_x",
        unit = "m",
        description = "High-gain observer's estimate of x (observer = 2)"
    )]
    #[var(
        local,
        name = "hgo.p_y",
        unit = "m",
        description = "High-gain observer's estimate of y (observer = 2)"
    )]
    #[var(
        local,
        name = "hgo.p_phi",
        unit = "rad",
        description = "High-gain observer's estimate of phi (observer = 2)"
    )]
    #[var(
        local,
        name = "hgo.q_x",
        unit = "m/s",
        description = "High-gain observer's estimate of the rate of x (observer = 2)"
    )]
    #[var(
        local,
        name = "hgo.q_y",
        unit = "m/s",
        description = "High-gain observer's estimate of the rate of y (observer = 2)"
    )]
    #[var(
        local,
        name = "hgo.q_phi",
        unit = "rad/s",
        description = "High-gain observer's estimate of the rate of phi (observer = 2)"
    )]
    #[var(
        local,
        name = "prefilter.p_x",
        unit = "m",
        description = "Prefiltered x (prefilter > 0)"
    )]
    #[var(
        local,
        name = "prefilter.p_y",
        unit = "m",
        description = "Prefiltered y (prefilter > 0)"
    )]
    #[var(
        local,
        name = "prefilter.p_phi",
        unit = "rad",
        description = "Prefiltered phi (prefilter > 0)"
    )]
    #[var(
        local,
        name = "prefilter.q_x",
        unit = "m/s",
        description = "Prefilter's rate of x (prefilter > 0)"
    )]
    #[var(
        local,
        name = "prefilter.q_y",
        unit = "m/s",
        description = "Prefilter's rate of y (prefilter > 0)"
    )]
    #[var(
        local,
        name = "prefilter.q_phi",
        unit = "rad/s",
        description = "Prefilter's rate of phi (prefilter > 0)"
    )]
    pub states: [f64; 23],
    #[var(
        local,
        each,
        name = "fuzzy.theta1[{}]",
        description = "Parameter {} of the fuzzy system g1_hat (eq. 12), adapted by eq. 19"
    )]
    pub theta1: [f64; 729],
    #[var(
        local,
        each,
        name = "fuzzy.theta2[{}]",
        description = "Parameter {} of the fuzzy system g2_hat (eq. 12), adapted by eq. 19"
    )]
    pub theta2: [f64; 243],
    /// The time derivatives of `states` (Model Exchange).
    #[var(
        local,
        name = "der(observer.x_hat)",
        unit = "m/s",
        derivative = "observer.x_hat",
        description = "Time derivative of observer.x_hat"
    )]
    #[var(
        local,
        name = "der(observer.y_hat)",
        unit = "m/s",
        derivative = "observer.y_hat",
        description = "Time derivative of observer.y_hat"
    )]
    #[var(
        local,
        name = "der(observer.phi_hat)",
        unit = "rad/s",
        derivative = "observer.phi_hat",
        description = "Time derivative of observer.phi_hat"
    )]
    #[var(
        local,
        name = "der(observer.z1)",
        unit = "m/s2",
        derivative = "observer.z1",
        description = "Time derivative of observer.z1"
    )]
    #[var(
        local,
        name = "der(observer.z2)",
        unit = "rad/s2",
        derivative = "observer.z2",
        description = "Time derivative of observer.z2"
    )]
    #[var(
        local,
        name = "der(sliding.integral1)",
        derivative = "sliding.integral1",
        description = "Time derivative of sliding.integral1"
    )]
    #[var(
        local,
        name = "der(sliding.integral2)",
        derivative = "sliding.integral2",
        description = "Time derivative of sliding.integral2"
    )]
    #[var(
        local,
        name = "der(robust.d2_hat1)",
        derivative = "robust.d2_hat1",
        description = "Time derivative of robust.d2_hat1"
    )]
    #[var(
        local,
        name = "der(robust.d2_hat2)",
        derivative = "robust.d2_hat2",
        description = "Time derivative of robust.d2_hat2"
    )]
    #[var(
        local,
        name = "der(filter.v_f)",
        unit = "m/s2",
        derivative = "filter.v_f",
        description = "Time derivative of filter.v_f"
    )]
    #[var(
        local,
        name = "der(filter.omega_f)",
        unit = "rad/s2",
        derivative = "filter.omega_f",
        description = "Time derivative of filter.omega_f"
    )]
    #[var(
        local,
        name = "der(hgo.p_x)",
        unit = "m/s",
        derivative = "hgo.p_x",
        description = "Time derivative of hgo.p_x"
    )]
    #[var(
        local,
        name = "der(hgo.p_y)",
        unit = "m/s",
        derivative = "hgo.p_y",
        description = "Time derivative of hgo.p_y"
    )]
    #[var(
        local,
        name = "der(hgo.p_phi)",
        unit = "rad/s",
        derivative = "hgo.p_phi",
        description = "Time derivative of hgo.p_phi"
    )]
    #[var(
        local,
        name = "der(hgo.q_x)",
        unit = "m/s2",
        derivative = "hgo.q_x",
        description = "Time derivative of hgo.q_x"
    )]
    #[var(
        local,
        name = "der(hgo.q_y)",
        unit = "m/s2",
        derivative = "hgo.q_y",
        description = "Time derivative of hgo.q_y"
    )]
    #[var(
        local,
        name = "der(hgo.q_phi)",
        unit = "rad/s2",
        derivative = "hgo.q_phi",
        description = "Time derivative of hgo.q_phi"
    )]
    #[var(
        local,
        name = "der(prefilter.p_x)",
        unit = "m/s",
        derivative = "prefilter.p_x",
        description = "Time derivative of prefilter.p_x"
    )]
    #[var(
        local,
        name = "der(prefilter.p_y)",
        unit = "m/s",
        derivative = "prefilter.p_y",
        description = "Time derivative of prefilter.p_y"
    )]
    #[var(
        local,
        name = "der(prefilter.p_phi)",
        unit = "rad/s",
        derivative = "prefilter.p_phi",
        description = "Time derivative of prefilter.p_phi"
    )]
    #[var(
        local,
        name = "der(prefilter.q_x)",
        unit = "m/s2",
        derivative = "prefilter.q_x",
        description = "Time derivative of prefilter.q_x"
    )]
    #[var(
        local,
        name = "der(prefilter.q_y)",
        unit = "m/s2",
        derivative = "prefilter.q_y",
        description = "Time derivative of prefilter.q_y"
    )]
    #[var(
        local,
        name = "der(prefilter.q_phi)",
        unit = "rad/s2",
        derivative = "prefilter.q_phi",
        description = "Time derivative of prefilter.q_phi"
    )]
    pub der_states: [f64; 23],
    #[var(
        local,
        each,
        name = "der(fuzzy.theta1[{}])",
        derivative = "fuzzy.theta1[{}]",
        description = "Time derivative of fuzzy.theta1[{}] (eq. 19)"
    )]
    pub der_theta1: [f64; 729],
    #[var(
        local,
        each,
        name = "der(fuzzy.theta2[{}])",
        derivative = "fuzzy.theta2[{}]",
        description = "Time derivative of fuzzy.theta2[{}] (eq. 19)"
    )]
    pub der_theta2: [f64; 243],
}

impl ControllerVars {
    /// The reference robot of the inputs.
    pub(crate) fn reference_input(&self) -> ReferenceSample {
        ReferenceSample {
            pose: [self.x_ref, self.y_ref, self.phi_ref],
            v_r: self.v_ref,
            omega_r: self.omega_ref,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::WmrController;
    use fmu_decl::{Kind, Value};

    #[test]
    fn declaration_is_consistent_and_its_defaults_are_section_v() {
        fmu_core::declaration::check::<WmrController>().unwrap();
        assert_eq!(
            ControllerVars::default().params,
            ControllerParams::default()
        );
        ControllerParams::default().validate().unwrap();
        let t = ControllerVars::table();
        assert_eq!([t[0].name, t[3].name, t[24].name], ["x", "u1", "v_r"]);
    }

    /// The state vector the declaration gives Model Exchange (the order of the `der(...)`
    /// variables) names the model's states in the model's own order: a block of declarations
    /// moved, or a derivative naming the wrong state, fails here.
    #[test]
    fn the_continuous_states_are_named_in_the_models_order() {
        let t = ControllerVars::table();
        let states: Vec<&str> = fmu_decl::continuous_states(t)
            .unwrap()
            .iter()
            .map(|&(state, _)| t[state].name)
            .collect();
        let theta = |n: usize, k: usize| (1..=k).map(move |i| format!("fuzzy.theta{n}[{i}]"));
        let expected: Vec<String> = wmr_model::controller::small_state_names()
            .iter()
            .map(|s| s.to_string())
            .chain(theta(1, RULES6))
            .chain(theta(2, RULES5))
            .collect();
        assert_eq!(states, expected);
    }

    #[test]
    fn every_integer_in_its_declared_range_is_accepted() {
        let mut v = ControllerVars::default();
        for (i, var) in ControllerVars::table().iter().enumerate() {
            if var.kind == Kind::Integer {
                let (lo, hi) = (var.min.unwrap() as i32, var.max.unwrap() as i32);
                for code in lo..=hi {
                    v.set(i, Value::Integer(code)).unwrap();
                }
                assert!(v.set(i, Value::Integer(hi + 1)).is_err(), "{}", var.name);
            }
        }
    }
}
