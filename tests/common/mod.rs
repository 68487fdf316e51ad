//! Shared test fixtures: hyper-dual AD and the Hock-Schittkowski problems.

#![allow(dead_code)]

pub mod ad;
pub mod hs;
pub mod hs_a;
pub mod hs_b;
pub mod reference;
pub mod suite;
