//! The examples' command-line flags: `--name value` pairs and bare `--flag`s.

use std::fmt::Display;
use std::str::FromStr;

/// The value after `--name`, if the flag is given; an error if it is given
/// without one.
pub fn value(name: &str) -> Result<Option<String>, String> {
    let args: Vec<String> = std::env::args().collect();
    match args.iter().position(|a| a == name) {
        None => Ok(None),
        Some(i) => args
            .get(i + 1)
            .cloned()
            .map(Some)
            .ok_or_else(|| format!("{name} needs a value")),
    }
}

/// [`value`] parsed; an unparsable value is an error that names the flag.
pub fn parsed<T: FromStr>(name: &str) -> Result<Option<T>, String>
where
    T::Err: Display,
{
    value(name)?
        .map(|v| v.parse().map_err(|e| format!("{name} {v}: {e}")))
        .transpose()
}

/// Whether the bare flag `--name` is given.
pub fn flag(name: &str) -> bool {
    std::env::args().any(|a| a == name)
}
