//! vlnbound-sensor's integration tests (one binary).

mod common;
mod config;
mod geometry;
mod look;
mod noise;
mod output;
mod real;
