//! Through the exported C functions of the built `.fmu` files (dlopened, as an importer does):
//! fmi2DoStep of the plant and of the controller at 1 ms, and the controller's exchange
//! (fmi2SetReal of the pose + fmi2GetReal of the voltages, which computes them), and the
//! plant's and the controller's Model Exchange evaluation (fmi2SetTime +
//! fmi2SetContinuousStates + fmi2GetDerivatives, what a solver calls per right-hand side; the
//! controller's with the pose set and the voltages read as a master's exchange does), and the
//! same evaluations through the FMI 3.0 archives (fmi3SetTime + fmi3SetContinuousStates +
//! fmi3GetContinuousStateDerivatives).
//! `./scripts/build-fmus && cargo bench -p wmr-fmu-tests`
use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use wmr_fmu_tests::raw::{Api, Log, OK};
use wmr_fmu_tests::raw3::{Api3, Inst, Log3};
use wmr_fmu_tests::{description, vr};

fn benches(c: &mut Criterion) {
    let (plant, ctrl) = (Api::of("wmr_plant"), Api::of("wmr_controller"));
    let (pmd, cmd) = (description("wmr_plant"), description("wmr_controller"));
    let log = Log::default();
    let cb = log.callbacks();
    let p = plant.new_instance(c"plant", &cb, false);
    let k = ctrl.new_instance(c"controller", &cb, false);
    let pose_c = [vr(&cmd, "x"), vr(&cmd, "y"), vr(&cmd, "phi")];
    let u_c = [vr(&cmd, "u1"), vr(&cmd, "u2")];
    let u_p = [vr(&pmd, "u1"), vr(&pmd, "u2")];
    plant.enter_init(p);
    ctrl.enter_init(k);
    assert_eq!(ctrl.set(k, &pose_c, &[0.1, 0.2, 0.0]), OK);
    assert_eq!(plant.set(p, &u_p, &[1.0, 0.5]), OK);
    unsafe {
        assert_eq!((plant.exit_initialization_mode)(p), OK);
        assert_eq!((ctrl.exit_initialization_mode)(k), OK);
    }
    let (mut tp, mut tc) = (0.0, 0.0);
    c.bench_function("c-abi/plant fmi2DoStep 1 ms", |b| {
        b.iter(|| {
            assert_eq!(plant.step(p, tp, 1e-3), OK);
            tp += 1e-3;
        })
    });
    c.bench_function("c-abi/controller fmi2DoStep 1 ms", |b| {
        b.iter(|| {
            assert_eq!(ctrl.step(k, tc, 1e-3), OK);
            tc += 1e-3;
        })
    });
    let mut u = [0.0; 2];
    let pose = [0.1, 0.2, 0.0];
    c.bench_function(
        "c-abi/controller fmi2DoStep 1 ms + SetReal(pose) + GetReal(u1, u2)",
        |b| {
            b.iter(|| unsafe {
                assert_eq!(
                    (ctrl.set_real)(k, pose_c.as_ptr(), 3, black_box(pose.as_ptr())),
                    OK
                );
                assert_eq!((ctrl.get_real)(k, u_c.as_ptr(), 2, u.as_mut_ptr()), OK);
                assert_eq!(ctrl.step(k, tc, 1e-3), OK);
                tc += 1e-3;
            })
        },
    );
    let me = plant.new_instance_of(0, c"plant-me", &cb, false);
    plant.enter_init(me);
    assert_eq!(plant.set(me, &u_p, &[1.0, 0.5]), OK);
    unsafe {
        assert_eq!((plant.exit_initialization_mode)(me), OK);
        assert_eq!((plant.enter_continuous_time_mode)(me), OK);
    }
    let (x, mut dx, mut t) = ([0.1, 0.2, 0.3, 0.4, 0.5], [0.0; 5], 0.0);
    c.bench_function(
        "c-abi/plant ME fmi2SetTime + SetContinuousStates + GetDerivatives",
        |b| {
            b.iter(|| unsafe {
                assert_eq!((plant.set_time)(me, t), OK);
                assert_eq!(
                    (plant.set_continuous_states)(me, black_box(x.as_ptr()), 5),
                    OK
                );
                assert_eq!((plant.get_derivatives)(me, dx.as_mut_ptr(), 5), OK);
                t += 1e-4;
            })
        },
    );
    let kme = ctrl.new_instance_of(0, c"controller-me", &cb, false);
    ctrl.enter_init(kme);
    assert_eq!(ctrl.set(kme, &pose_c, &[0.1, 0.2, 0.0]), OK);
    unsafe {
        assert_eq!((ctrl.exit_initialization_mode)(kme), OK);
        assert_eq!((ctrl.enter_continuous_time_mode)(kme), OK);
    }
    let nx = 995;
    let (mut xc, mut dxc) = (vec![0.0; nx], vec![0.0; nx]);
    assert_eq!(
        unsafe { (ctrl.get_continuous_states)(kme, xc.as_mut_ptr(), nx) },
        OK
    );
    t = 0.0;
    c.bench_function(
        "c-abi/controller ME fmi2SetTime + SetContinuousStates + SetReal(pose) + GetReal(u1, u2) + GetDerivatives",
        |b| {
            b.iter(|| unsafe {
                assert_eq!((ctrl.set_time)(kme, t), OK);
                assert_eq!(
                    (ctrl.set_continuous_states)(kme, black_box(xc.as_ptr()), nx),
                    OK
                );
                assert_eq!((ctrl.set_real)(kme, pose_c.as_ptr(), 3, pose.as_ptr()), OK);
                assert_eq!((ctrl.get_real)(kme, u_c.as_ptr(), 2, u.as_mut_ptr()), OK);
                assert_eq!((ctrl.get_derivatives)(kme, dxc.as_mut_ptr(), nx), OK);
                t += 1e-4;
            })
        },
    );
    unsafe {
        (plant.free_instance)(p);
        (plant.free_instance)(me);
        (ctrl.free_instance)(k);
        (ctrl.free_instance)(kme);
    }
    let log3 = Log3::default();
    let me3 = |api: &Api3, pose: &[(u32, f64)]| -> Inst {
        let c = api.new_me_instance(c"me3", &log3);
        assert_eq!(api.enter_init(c), OK);
        for &(vr, v) in pose {
            assert_eq!(api.set(c, &[vr], &[v]), OK);
        }
        unsafe {
            assert_eq!((api.exit_initialization_mode)(c), OK);
            assert_eq!((api.enter_continuous_time_mode)(c), OK);
        }
        c
    };
    let plant3 = Api3::of("wmr_plant");
    let p3 = me3(&plant3, &[(u_p[0], 1.0), (u_p[1], 0.5)]);
    t = 0.0;
    c.bench_function(
        "c-abi/plant ME fmi3SetTime + SetContinuousStates + GetContinuousStateDerivatives",
        |b| {
            b.iter(|| unsafe {
                assert_eq!((plant3.set_time)(p3, t), OK);
                assert_eq!(
                    (plant3.set_continuous_states)(p3, black_box(x.as_ptr()), 5),
                    OK
                );
                assert_eq!(
                    (plant3.get_continuous_state_derivatives)(p3, dx.as_mut_ptr(), 5),
                    OK
                );
                t += 1e-4;
            })
        },
    );
    let ctrl3 = Api3::of("wmr_controller");
    let pose_set: Vec<(u32, f64)> = pose_c.iter().copied().zip(pose).collect();
    let k3 = me3(&ctrl3, &pose_set);
    t = 0.0;
    c.bench_function(
        "c-abi/controller ME fmi3SetTime + SetContinuousStates + SetFloat64(pose) + GetFloat64(u1, u2) + GetContinuousStateDerivatives",
        |b| {
            b.iter(|| unsafe {
                assert_eq!((ctrl3.set_time)(k3, t), OK);
                assert_eq!(
                    (ctrl3.set_continuous_states)(k3, black_box(xc.as_ptr()), nx),
                    OK
                );
                assert_eq!(ctrl3.set(k3, &pose_c, &pose), OK);
                assert_eq!(
                    (ctrl3.get_float64)(k3, u_c.as_ptr(), 2, u.as_mut_ptr(), 2),
                    OK
                );
                assert_eq!(
                    (ctrl3.get_continuous_state_derivatives)(k3, dxc.as_mut_ptr(), nx),
                    OK
                );
                t += 1e-4;
            })
        },
    );
    unsafe {
        (plant3.free_instance)(p3);
        (ctrl3.free_instance)(k3);
    }
}

criterion_group! {
    name = c_abi;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(c_abi);
