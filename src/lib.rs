//! spacearm facade
