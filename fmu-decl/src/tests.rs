use crate::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    Fast = 1,
    Exact = 2,
}
integer_enum!(Mode { Fast = 1, Exact = 2 });

#[derive(Debug, Clone, PartialEq, Declared)]
struct Inner {
    /// Mass
    #[var(name = "m", unit = "kg", start = 2.0, min = f64::MIN_POSITIVE)]
    mass: f64,
    #[var(name = "a1", start = 1.0, description = "First")]
    #[var(name = "a2", start = 3.0, description = "Second")]
    a: [f64; 2],
}

#[derive(Debug, Clone, PartialEq, Declared)]
struct Outer {
    /// Measured position
    #[var(input, unit = "m")]
    x: f64,
    /// Command, a function of x
    #[var(output, unit = "V", depends = ["x"])]
    u: f64,
    #[var(flatten)]
    inner: Inner,
    /// Mode switch
    #[var(start = Mode::Exact, min = 1, max = 2)]
    mode: Mode,
    /// Limit on
    #[var(start = true)]
    on: bool,
    /// A label
    #[var(start = "robot", variability = "tunable")]
    label: String,
    /// Counter output
    #[var(output)]
    count: i32,
    #[var(skip)]
    scratch: u64,
}

#[test]
fn table_is_flattened_in_declaration_order_with_start_values() {
    let t = Outer::table();
    let names: Vec<_> = t.iter().map(|v| v.name).collect();
    assert_eq!(
        names,
        ["x", "u", "m", "a1", "a2", "mode", "on", "label", "count"]
    );
    assert_eq!(Outer::LEN, 9);
    assert_eq!(t[0].start, Some(OwnedValue::Real(0.0)));
    assert_eq!(t[1].start, None, "outputs are calculated");
    assert_eq!(t[2].start, Some(OwnedValue::Real(2.0)));
    assert_eq!(t[2].unit, Some("kg"));
    assert_eq!(t[2].description, "Mass");
    assert_eq!(t[4].description, "Second");
    assert_eq!(t[5].kind, Kind::Integer);
    assert_eq!(t[5].start, Some(OwnedValue::Integer(2)));
    assert_eq!((t[5].min, t[5].max), (Some(1.0), Some(2.0)));
    assert_eq!(t[6].kind, Kind::Boolean);
    assert_eq!(t[7].start, Some(OwnedValue::String("robot".into())));
    assert_eq!(t[7].variability, Variability::Tunable);
    assert_eq!(t[0].variability, Variability::Continuous);
    assert_eq!(t[2].variability, Variability::Fixed);
    assert_eq!(t[8].variability, Variability::Discrete);
    assert_eq!(t[1].depends_on, ["x"]);
    check_table(t).unwrap();
}

#[test]
fn get_and_set_reach_the_fields_and_refuse_what_does_not_fit() {
    let mut o = Outer::default();
    assert_eq!(o.inner.a, [1.0, 3.0]);
    assert_eq!(o.mode, Mode::Exact);
    o.set(3, Value::Real(7.0)).unwrap();
    assert_eq!(o.inner.a, [7.0, 3.0]);
    o.set(5, Value::Integer(1)).unwrap();
    assert_eq!(o.mode, Mode::Fast);
    assert_eq!(o.get(5), Some(Value::Integer(1)));
    o.set(7, Value::String("bench")).unwrap();
    assert_eq!(o.get(7), Some(Value::String("bench")));
    let before = o.clone();
    assert!(
        o.set(5, Value::Integer(3))
            .unwrap_err()
            .contains("not one of the codes 1 2")
    );
    assert!(
        o.set(2, Value::Integer(3))
            .unwrap_err()
            .contains("Integer value given to a Real")
    );
    assert!(o.set(9, Value::Real(0.0)).is_err());
    assert_eq!(o, before, "a refused set changes nothing");
    assert_eq!(o.get(9), None);
    o.set_named("on", Value::Boolean(false)).unwrap();
    assert!(!o.on);
    assert!(
        o.set_named("nope", Value::Real(1.0))
            .unwrap_err()
            .contains("`nope`")
    );
}

#[test]
fn names_follow_the_struct() {
    assert_eq!(Outer::NAMES.inner.mass, "m");
    assert_eq!(Outer::NAMES.inner.a, ["a1", "a2"]);
    assert_eq!(Outer::NAMES.x, "x");
}

#[test]
fn numbers_in_messages_are_readable() {
    assert_eq!(number(f64::MIN_POSITIVE), "2.2250738585072014e-308");
    assert_eq!(number(0.5), "0.5");
    assert_eq!(number(-40.0), "-40");
    assert_eq!(number(1e20), "1e20");
    let v = &Inner::table()[0];
    assert_eq!(
        v.out_of_range(-1.0).unwrap(),
        "`m` = -1 is outside its range (0, inf)"
    );
    assert_eq!(v.out_of_range(1.0), None);
}

#[test]
fn check_finds_broken_tables() {
    let mut t = Outer::table().to_vec();
    t[8].name = "x";
    assert!(check_table(&t).unwrap_err().contains("twice"));
    let mut t = Outer::table().to_vec();
    t[1].depends_on = &["m"];
    assert!(check_table(&t).unwrap_err().contains("not an input"));
    let mut t = Outer::table().to_vec();
    t[2].start = Some(OwnedValue::Real(-1.0));
    assert!(check_table(&t).unwrap_err().contains("outside its range"));
}

/// An array of states and one of their derivatives, each declared by one `each` attribute.
#[derive(Debug, Clone, PartialEq, Declared)]
struct Each {
    #[var(
        local,
        each,
        name = "q[{}]",
        unit = "m",
        description = "Position {} of the chain"
    )]
    q: [f64; 3],
    #[var(
        local,
        each,
        name = "der(q[{}])",
        derivative = "q[{}]",
        description = "Rate of position {}"
    )]
    dq: [f64; 3],
}

#[test]
fn each_declares_every_element_with_its_index() {
    let t = Each::table();
    let names: Vec<_> = t.iter().map(|v| v.name).collect();
    assert_eq!(
        names,
        [
            "q[1]",
            "q[2]",
            "q[3]",
            "der(q[1])",
            "der(q[2])",
            "der(q[3])"
        ]
    );
    assert_eq!(t[2].description, "Position 3 of the chain");
    assert_eq!((t[1].unit, t[4].derivative_of), (Some("m"), Some("q[2]")));
    assert_eq!(Each::NAMES.dq[0], "der(q[1])");
    check_table(t).unwrap();
    assert_eq!(continuous_states(t).unwrap(), [(0, 3), (1, 4), (2, 5)]);
}

#[test]
fn reals_are_the_rest_of_one_real_field() {
    let mut e = Each {
        q: [1.0, 2.0, 3.0],
        dq: [4.0, 5.0, 6.0],
    };
    assert_eq!(
        e.reals(1),
        Some(&[2.0, 3.0][..]),
        "the rest of `q`, not into `dq`"
    );
    assert_eq!(e.reals(3), Some(&[4.0, 5.0, 6.0][..]));
    assert_eq!(e.reals(6), None);
    e.reals_mut(4).unwrap()[1] = 9.0;
    assert_eq!(e.dq, [4.0, 5.0, 9.0]);
    let o = Outer::default();
    assert_eq!(o.reals(0), Some(&[0.0][..]), "a scalar Real");
    assert_eq!(
        o.reals(3),
        Some(&[1.0, 3.0][..]),
        "inside a flattened block"
    );
    assert_eq!(
        (o.reals(5), o.reals(6), o.reals(7)),
        (None, None, None),
        "Integer, Boolean, String"
    );
}

/// The same block flattened twice: tunable where one user says so, fixed in the other.
#[derive(Debug, Clone, PartialEq, Declared)]
struct TwoUses {
    #[var(flatten, tunable = ["m", "a2"])]
    live: Inner,
}

#[test]
fn a_flattened_block_is_tunable_only_where_its_user_says_so() {
    let variability = |t: &[Variable]| t.iter().map(|v| v.variability).collect::<Vec<_>>();
    use Variability::{Fixed, Tunable};
    assert_eq!(variability(TwoUses::table()), [Tunable, Fixed, Tunable]);
    assert_eq!(variability(Inner::table()), [Fixed, Fixed, Fixed]);
    let unknown = std::panic::catch_unwind(|| {
        let mut rows = Inner::table().to_vec();
        make_tunable(&mut rows, &["mass"]);
    });
    assert!(unknown.is_err(), "a name that is no variable of the block");
}
