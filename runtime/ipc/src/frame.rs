//! [`Frame`]: what a payload type must be to travel on a topic. Below both the typed topics
//! ([`crate::topics`]) and the ports ([`crate::Publisher`], [`crate::Subscriber`]), which bound
//! their frame types by it.

use iceoryx2::prelude::ZeroCopySend;
use std::fmt::Debug;

/// What a frame type must be to travel on a topic: a self-contained `Copy` value iceoryx2 may
/// place in shared memory. Every `frames::*Frame` is one.
pub trait Frame: ZeroCopySend + Copy + Debug + 'static {}

impl<T: ZeroCopySend + Copy + Debug + 'static> Frame for T {}
