//! spacearm-capability
