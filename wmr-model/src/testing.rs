//! Test support: a dynamic state copied from one model to another through its one visit
//! function ([`fmu_decl::state::StateVisitor`]), as an FMU state does it, without the FMI layer.

use fmu_decl::state::StateVisitor;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Field {
    Real(f64),
    Flag(bool),
    Word(u64),
    Count(usize),
}

/// Every field a visit hands over, in order.
struct Record(Vec<Field>);

impl StateVisitor for Record {
    fn real(&mut self, _: &str, x: &mut f64) {
        self.0.push(Field::Real(*x));
    }
    fn flag(&mut self, _: &str, x: &mut bool) {
        self.0.push(Field::Flag(*x));
    }
    fn word(&mut self, _: &str, x: &mut u64) {
        self.0.push(Field::Word(*x));
    }
    fn count(&mut self, _: &str, n: &mut usize, _: usize) {
        self.0.push(Field::Count(*n));
    }
}

/// Writes a [`Record`] back, field by field; a field of another kind is a test failure.
struct Replay(std::vec::IntoIter<Field>);

impl StateVisitor for Replay {
    fn real(&mut self, what: &str, x: &mut f64) {
        match self.0.next() {
            Some(Field::Real(v)) => *x = v,
            other => panic!("{what}: a number expected, {other:?} recorded"),
        }
    }
    fn flag(&mut self, what: &str, x: &mut bool) {
        match self.0.next() {
            Some(Field::Flag(v)) => *x = v,
            other => panic!("{what}: a flag expected, {other:?} recorded"),
        }
    }
    fn word(&mut self, what: &str, x: &mut u64) {
        match self.0.next() {
            Some(Field::Word(v)) => *x = v,
            other => panic!("{what}: a word expected, {other:?} recorded"),
        }
    }
    fn count(&mut self, what: &str, n: &mut usize, max: usize) {
        match self.0.next() {
            Some(Field::Count(v)) if v <= max => *n = v,
            other => panic!("{what}: a count up to {max} expected, {other:?} recorded"),
        }
    }
}

/// Copies the state `save` visits into the one `load` visits; returns the number of fields.
pub fn copy_state(
    save: impl FnOnce(&mut dyn StateVisitor),
    load: impl FnOnce(&mut dyn StateVisitor),
) -> usize {
    let mut r = Record(Vec::new());
    save(&mut r);
    let n = r.0.len();
    let mut p = Replay(r.0.into_iter());
    load(&mut p);
    assert_eq!(
        p.0.next(),
        None,
        "the restore read fewer fields than were saved"
    );
    n
}
