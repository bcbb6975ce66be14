//! Profile formats.
