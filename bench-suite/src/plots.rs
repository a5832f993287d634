//! Figures (in progress).
