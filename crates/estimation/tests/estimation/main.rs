//! Integration tests of lqg-estimation: one binary, one module per topic.

mod common;
mod dlqe_fixture;
mod errors;
mod kalman;
mod kernels;
mod observers;
