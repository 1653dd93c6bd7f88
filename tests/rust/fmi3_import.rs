//! The FMI 3.0 build of the sensor imported with the `fmi` crate's FMI 3.0 support, as a Rust
//! user would, against its FMI 2.0 build through the same crate: the same measurements to the
//! last bit, and the FMI 3.0 step's outputs.
//!
//! The plant's and the controller's FMI 3.0 descriptions cannot be read by the `fmi` crate
//! 0.8: its FMI 3.0 schema (fmi-schema 0.8.0, `fmi3/unit.rs`) names the BaseUnit exponents of
//! ampere and kelvin `a` and `k` instead of the standard's `A` and `K`, and refuses unknown
//! attributes, so any unit with an ampere exponent (V, Ohm, N.m/A) fails to parse. fmpy
//! validates the same files against the FMI 3.0 XSD and runs them (tests/python/test_fmi3.py),
//! and tests/rust/fmi3_abi.rs drives their C ABI directly. The sensor uses only m, rad and s.
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation as _, Common as _};
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::{CoSimulation, Common, Fmi3Model, GetSet};
use wmr_fmu_tests::{description, fmu_path, vr};

const ID: &str = "wmr_sensor";

/// The measured pose over 1000 steps of 1 ms of a pose moving along a line, with 1 mm / 1 mrad
/// of noise, seed 7 and a 3 ms delay, through the FMI 3.0 build.
fn measured3() -> Vec<[f64; 3]> {
    let md = description(ID);
    let import: Fmi3Import = fmi::import::from_path(fmu_path(&format!("fmi3/{ID}"))).unwrap();
    let mut s = import
        .instantiate_cs("sensor", false, true, false, false, &[])
        .expect("instantiate");
    let params = ["sigma_xy", "sigma_phi", "delay"].map(|n| vr(&md, n));
    s.set_float64(&params, &[1e-3, 1e-3, 3e-3]).unwrap();
    s.set_int32(&[vr(&md, "seed")], &[7]).unwrap();
    s.enter_initialization_mode(None, 0.0, None).unwrap();
    s.exit_initialization_mode().unwrap();
    let pose = ["x", "y", "phi"].map(|n| vr(&md, n));
    let meas = ["x_meas", "y_meas", "phi_meas"].map(|n| vr(&md, n));
    let mut rows = Vec::new();
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        s.set_float64(&pose, &[0.5 * t, 0.2, t]).unwrap();
        let mut m = [0.0; 3];
        s.get_float64(&meas, &mut m).unwrap();
        rows.push(m);
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        s.do_step(
            t,
            1e-3,
            true,
            &mut event,
            &mut terminate,
            &mut early,
            &mut last,
        )
        .unwrap();
        assert!(!event && !terminate && !early && last == t + 1e-3);
    }
    rows
}

/// The same through the FMI 2.0 build.
fn measured2() -> Vec<[f64; 3]> {
    let md = description(ID);
    let import: Fmi2Import = fmi::import::from_path(fmu_path(ID)).unwrap();
    let mut s = import.instantiate_cs("sensor", false, true).unwrap();
    s.setup_experiment(None, 0.0, None).unwrap();
    let params = ["sigma_xy", "sigma_phi", "delay"].map(|n| vr(&md, n));
    s.set_real(&params, &[1e-3, 1e-3, 3e-3]).unwrap();
    s.set_integer(&[vr(&md, "seed")], &[7]).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    let pose = ["x", "y", "phi"].map(|n| vr(&md, n));
    let meas = ["x_meas", "y_meas", "phi_meas"].map(|n| vr(&md, n));
    let mut rows = Vec::new();
    for k in 0..1000 {
        let t = k as f64 * 1e-3;
        s.set_real(&pose, &[0.5 * t, 0.2, t]).unwrap();
        let mut m = [0.0; 3];
        s.get_real(&meas, &mut m).unwrap();
        rows.push(m);
        s.do_step(t, 1e-3, true).unwrap();
    }
    rows
}

#[test]
fn the_fmi3_sensor_measures_what_its_fmi2_build_does_to_the_last_bit() {
    let (a, b) = (measured3(), measured2());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(
            x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits()),
            "point {k}: {x:?} != {y:?}"
        );
    }
    // Noisy and delayed: not the pose itself.
    assert!(a[500][0] != 0.5 * 0.5 && (a[500][0] - 0.5 * 0.497).abs() < 0.01);
}
