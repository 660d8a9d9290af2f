//! Integration tests of lqg-estimation: one binary, one module per topic.

mod common;
mod dlqe_fixture;
mod dlqe_into;
mod errors;
mod kalman;
mod kernels;
mod observers;

#[global_allocator]
static ALLOC: common::CountingAlloc = common::CountingAlloc;
