//! The status every FMI function returns, the same codes in both versions (fmi2Status,
//! fmi3Status).

/// The status of a call: fmi2Status and fmi3Status alike.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok = 0,
    Warning = 1,
    Discard = 2,
    Error = 3,
    Fatal = 4,
    Pending = 5,
}
