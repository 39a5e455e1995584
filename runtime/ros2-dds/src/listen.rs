//! [`CmdVelListener`]: a ROS 2 node, `/pfnav/<name>`, hearing `/cmd_vel` as a ROS 2 subscriber
//! with its defaults does (reliable, volatile, keep last 10), for `pfnav bench`'s ROS 2 section:
//! each Twist with the writer's sequence number and source timestamp, so that the bench can tell
//! which command it is and when it came. It waits in a poll on the subscription (mio, woken by
//! RustDDS when a sample is in), never spinning.

use crate::Error;
use crate::bridge::{RELIABLE, dds, join, subscription_to};
use ros2::msg::Twist;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::dds::{Context, Node, Subscription};
use std::time::Duration;

/// One Twist heard on `/cmd_vel`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeardTwist {
    /// The message.
    pub twist: Twist,
    /// Its writer's sequence number: 1 for the writer's first write, one more each write.
    pub sequence: i64,
    /// When the writer wrote it (its wall clock, ns since the Unix epoch), if it said.
    pub source_unix_ns: Option<i64>,
}

/// A ROS 2 node subscribed to `/cmd_vel`.
pub struct CmdVelListener {
    // The subscription first: it is dropped before the node and the context it lives in.
    cmd_vel: Subscription<Twist>,
    poll: Poll,
    events: Events,
    _node: Node,
    _context: Context,
    /// Samples that came but did not decode.
    undecoded: u64,
}

impl std::fmt::Debug for CmdVelListener {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CmdVelListener")
            .field("undecoded", &self.undecoded)
            .finish_non_exhaustive()
    }
}

/// The poll token of the subscription.
const CMD_VEL: Token = Token(0);

impl CmdVelListener {
    /// Joins DDS domain `domain` as the ROS 2 node `/pfnav/<name>` subscribed to `/cmd_vel`.
    pub fn open(domain: u16, name: &str) -> Result<Self, Error> {
        let (context, mut node) = join(domain, name)?;
        let mut cmd_vel = subscription_to::<Twist>(&mut node, "cmd_vel", &RELIABLE)?;
        let poll = Poll::new().map_err(dds("creating a poll"))?;
        poll.registry()
            .register(&mut cmd_vel, CMD_VEL, Interest::READABLE)
            .map_err(dds("registering the subscription"))?;
        Ok(Self {
            cmd_vel,
            poll,
            events: Events::with_capacity(4),
            _node: node,
            _context: context,
            undecoded: 0,
        })
    }

    /// Blocks until a sample may have come, or `timeout`. The wake is edge-triggered: take
    /// every sample ([`CmdVelListener::take`] until `None`) after each.
    pub fn wait(&mut self, timeout: Duration) -> Result<(), Error> {
        match self.poll.poll(&mut self.events, Some(timeout)) {
            Ok(()) => Ok(()),
            Err(error) if error.kind() == std::io::ErrorKind::Interrupted => Ok(()),
            Err(error) => Err(dds("waiting for /cmd_vel")(error)),
        }
    }

    /// The next Twist that came, oldest first; `None` when none is left.
    pub fn take(&mut self) -> Option<HeardTwist> {
        loop {
            match self.cmd_vel.take() {
                Ok(Some((twist, info))) => {
                    return Some(HeardTwist {
                        twist,
                        sequence: info.sequence_number(),
                        source_unix_ns: info.source_timestamp().map(|t| t.to_nanos()),
                    });
                }
                Ok(None) => return None,
                Err(_) => self.undecoded += 1,
            }
        }
    }

    /// Samples that came but did not decode, so far.
    pub fn undecoded(&self) -> u64 {
        self.undecoded
    }
}
