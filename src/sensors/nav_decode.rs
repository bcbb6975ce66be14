//! nav decode
