//! Chapter 4 reproduction. **Not implemented yet.**

use std::error::Error;

pub(crate) fn run(_args: &[String]) -> Result<(), Box<dyn Error>> {
    Err("reproduce chapter4 is not implemented yet".into())
}
