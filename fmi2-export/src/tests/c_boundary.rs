//! The toy model through the C entry points: a panic becomes fmi2Fatal, a `file:` URI is read as
//! its local folder, and the GUID an instantiation checks is computed once.

use super::*;

#[test]
fn panic_in_do_step_becomes_fatal_through_the_c_entry_points() {
    use crate::ffi;
    use std::ffi::c_int;
    let cb = crate::testing::silent_callbacks();
    let (_, guid) = crate::description::model_description_xml::<Toy>().unwrap();
    let guid = std::ffi::CString::new(guid).unwrap();
    unsafe {
        let c =
            ffi::instantiate::<Toy>(c"t".as_ptr(), 1, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
        assert!(!c.is_null());
        assert_eq!(ffi::set::<Toy, i32>(c, &MODE, 1, &2), 0);
        assert_eq!(ffi::setup_experiment::<Toy>(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(ffi::enter_initialization_mode::<Toy>(c), 0);
        assert_eq!(ffi::exit_initialization_mode::<Toy>(c), 0);
        assert_eq!(ffi::do_step::<Toy>(c, 0.0, 0.1, 1), Status::Fatal as c_int);
        assert_eq!(
            ffi::reset::<Toy>(c),
            Status::Error as c_int,
            "fatal: only free is allowed"
        );
        ffi::free_instance::<Toy>(c);
        // A name of white space only is refused, and so is the wrong GUID.
        assert!(
            ffi::instantiate::<Toy>(
                c" \t".as_ptr(),
                1,
                guid.as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0
            )
            .is_null()
        );
        assert!(
            ffi::instantiate::<Toy>(
                c"t".as_ptr(),
                1,
                c"{x}".as_ptr(),
                std::ptr::null(),
                &cb,
                0,
                0
            )
            .is_null()
        );
    }
}

#[test]
fn a_file_uri_is_read_as_its_local_folder() {
    use crate::ffi::local_folder;
    use std::path::PathBuf;
    let p = |s: &str| Some(PathBuf::from(s));
    assert_eq!(
        local_folder("file:///tmp/fmu/resources/"),
        p("/tmp/fmu/resources/")
    );
    assert_eq!(local_folder("file://localhost/tmp/a%20b/"), p("/tmp/a b/"));
    assert_eq!(local_folder("file:/tmp/x"), p("/tmp/x"));
    for bad in [
        "http://host/x",
        "file://server/x",
        "file:relative",
        "file:///%zz",
        "/tmp/x",
    ] {
        assert_eq!(local_folder(bad), None, "{bad}");
    }
}

/// The token an instantiation checks is computed once per model and version, then kept.
#[test]
fn the_instantiation_token_is_computed_once_per_model_and_version() {
    use fmu_core::declaration::cached_token;
    use fmu_core::states::Version;
    let (_, guid) = crate::description::model_description_xml::<Toy>().unwrap();
    // The first call may compute it (or another test's instantiation did); later ones do not.
    assert_eq!(
        cached_token::<Toy>(Version::Fmi2, || Ok(guid.clone())).unwrap(),
        guid
    );
    let mut calls = 0;
    for _ in 0..3 {
        let got = cached_token::<Toy>(Version::Fmi2, || {
            calls += 1;
            Ok(guid.clone())
        });
        assert_eq!(got.unwrap(), guid);
    }
    assert_eq!(calls, 0, "kept after the first");
    // Another version is another token; an error is handed on and not kept.
    let other = cached_token::<Toy>(Version::Fmi3, || Err("no description".into()));
    assert_eq!(other.unwrap_err(), "no description");
    let v3 = "{00000000-0000-0000-0000-000000000003}".to_string();
    assert_eq!(
        cached_token::<Toy>(Version::Fmi3, || Ok(v3.clone())).unwrap(),
        v3
    );
    assert_eq!(
        cached_token::<Toy>(Version::Fmi2, || unreachable!()).unwrap(),
        guid
    );
}
