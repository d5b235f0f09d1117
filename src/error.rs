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

/// A number as messages print it: the shortest text that reads back to it, in exponent form
/// outside [1e-4, 1e7) (`1e-300`, `1.7320508075688772e-5`, `0.25`, `2000`), so that a value a
/// user typed as `1e-300` is not echoed as 300 digits.
pub fn short(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(short(1e-300), "1e-300");
        assert_eq!(short(0.0173), "0.0173");
        assert_eq!(short(1.73e-5), "1.73e-5");
        assert_eq!(short(2000.0), "2000");
        assert_eq!(short(1e9), "1e9");
        assert_eq!(short(-0.5), "-0.5");
        assert_eq!(short(f64::NAN), "NaN");
    }
}
