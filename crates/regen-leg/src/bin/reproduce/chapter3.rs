//! Chapter 3 reproduction. **Not implemented yet.**

use std::error::Error;

pub(crate) fn run(_args: &[String]) -> Result<(), Box<dyn Error>> {
    Err("reproduce chapter3 is not implemented yet".into())
}
