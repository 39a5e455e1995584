//! PF/TF composition (work in progress).
