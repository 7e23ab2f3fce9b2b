//! The paper's worked examples as functions returning plain data, shared by the example
//! programs (which print and plot them) and the tests (which check them).

pub mod jump;
pub mod jumping_leg;
pub mod release;
