//! One line for an error and its causes, each cause named once.
//!
//! anyhow's `{:#}` joins every error of the chain with `": "`. Errors that print their source
//! in their own message as well (`#[error("CAN socket: {0}")]` with `#[from]`, and the OS
//! errors inside them) then repeat it: `CAN socket: No such device (os error 19): No such
//! device (os error 19)`. [`chain`] skips a cause whose text the line already holds.

use std::{error::Error, fmt::Write as _};

/// The messages of `errors` (outermost first, as `anyhow::Error::chain` yields them) joined
/// with `": "`, leaving out every message already contained in the text so far.
///
/// ```
/// use std::{error::Error, fmt, io};
/// /// An error that prints its source in its own message, and returns it as `source()` too.
/// #[derive(Debug)]
/// struct Socket(io::Error);
/// impl fmt::Display for Socket {
///     fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
///         write!(f, "CAN socket: {}", self.0)
///     }
/// }
/// impl Error for Socket {
///     fn source(&self) -> Option<&(dyn Error + 'static)> {
///         Some(&self.0)
///     }
/// }
/// let e = Socket(io::Error::from_raw_os_error(19));
/// let line = can_transport::report::chain(std::iter::successors(
///     Some(&e as &(dyn Error + 'static)),
///     |&e| e.source(),
/// ));
/// assert_eq!(line.matches("os error 19").count(), 1, "{line}");
/// assert!(line.starts_with("CAN socket: "), "{line}");
/// ```
pub fn chain<'a>(errors: impl IntoIterator<Item = &'a (dyn Error + 'static)>) -> String {
    let mut line = String::new();
    for e in errors {
        let text = e.to_string();
        if line.contains(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        let _ = write!(line, "{text}");
    }
    line
}
