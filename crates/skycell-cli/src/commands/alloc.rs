//! `skycell alloc`: one allocation instance from stdin, its solution as JSON.

use std::io::Read;

use anyhow::{Context, anyhow};

use crate::{Failure, input};

pub fn alloc() -> Result<(), Failure> {
    let mut text = String::new();
    std::io::stdin().read_to_string(&mut text).context("cannot read stdin")?;
    let inst: skycell::allocation::Instance =
        serde_json::from_str(&text).map_err(|e| input(anyhow!("alloc input is not a valid instance: {e}")))?;
    let sol = inst.solve().map_err(input)?;
    println!("{}", serde_json::to_string(&sol)?);
    Ok(())
}
