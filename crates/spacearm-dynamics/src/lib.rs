//! spacearm-dynamics
