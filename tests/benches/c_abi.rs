//! Through the exported C functions of the built `.fmu` files (dlopened, as an importer does):
//! fmi2DoStep of the plant and of the controller at 1 ms, and the controller's exchange
//! (fmi2SetReal of the pose + fmi2GetReal of the voltages, which computes them), and the
//! plant's and the controller's Model Exchange evaluation (fmi2SetTime +
//! fmi2SetContinuousStates + fmi2GetDerivatives, what a solver calls per right-hand side; the
//! controller's with the pose set and the voltages read as a master's exchange does).
//! `./scripts/build-fmus && cargo bench -p wmr-fmu-tests`
use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use wmr_fmu_tests::raw::{Api, Log, OK};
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
}

criterion_group! {
    name = c_abi;
    config = Criterion::default().warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(c_abi);
