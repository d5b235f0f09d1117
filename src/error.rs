//! What kind of failure an error is. Every error type of the crate has a `class()`, and
//! [`error_class`](crate::error_class) finds it for any error in a chain, so that a caller (the
//! command line's exit codes) decides in one place what to do with each kind.

/// The kind of a failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorClass {
    /// The input (a robot file, a request) cannot be used as given.
    BadInput,
    /// A file could not be read or written.
    Io,
    /// The tool caught itself wrong: a result that contradicts itself. A bug.
    Inconsistent,
    /// A numerical solver failed where it should not. A bug.
    Solver,
}
