//! pfnav on ROS 2's wire: the run's topics published over DDS as a ROS 2 node does, with ROS 2's
//! names (`/cmd_vel` is the DDS topic `rt/cmd_vel`), types (`geometry_msgs::msg::dds_::Twist_`)
//! and QoS, so that any ROS 2 tool on the same `ROS_DOMAIN_ID` sees them with no bridge of its
//! own. The messages are the `ros2` crate's ([`ros2::msg`]); this crate only carries them:
//! [`Bridge`] publishes a run, [`RobotLink`] drives a ROS 2 robot, [`CmdVelListener`] hears
//! `/cmd_vel` for the benchmark, through ros2-client on RustDDS (no ROS install).
//!
//! Not a pure crate: DDS opens UDP sockets and runs RustDDS's event-loop thread, so it lives
//! apart from `ros2`, which reads no clock and does no I/O.
//!
//! Discovery: RustDDS announces itself both by multicast (`239.255.0.1`) on every interface
//! that has it and by unicast to the well-known discovery ports of `127.0.0.1`, so a peer on the
//! same host finds it even where the loopback interface has no multicast (Linux's `lo` by
//! default); a peer configured for unicast localhost discovery (Cyclone DDS with
//! `Peers/Peer address="127.0.0.1"`, as the tests run it) meets it there.

pub mod bridge;
pub mod driver;
pub mod listen;

pub use bridge::{Bridge, Counts};
pub use driver::RobotLink;
pub use listen::{CmdVelListener, HeardTwist};

/// The environment variable that says which DDS domain ROS 2 nodes talk in.
pub const DOMAIN_VARIABLE: &str = "ROS_DOMAIN_ID";

/// The largest domain id ROS 2 allows (REP 2014's range, the largest whose ports fit a UDP port
/// for every participant ROS 2 counts on).
pub const MAX_DOMAIN_ID: u16 = 232;

/// What can go wrong opening or using the bridge.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// `ROS_DOMAIN_ID` is not a number from 0 to 232.
    #[error(
        "{DOMAIN_VARIABLE}={0:?}: a ROS 2 domain id is a whole number from 0 to {MAX_DOMAIN_ID} \
         (unset means 0)"
    )]
    BadDomain(String),
    /// RustDDS or ros2-client refused to create an entity.
    #[error("DDS: {0}")]
    Dds(String),
}

/// The domain id `value` of `ROS_DOMAIN_ID` names: 0 when unset or blank, as ROS 2 has it.
pub fn domain_id(value: Option<&str>) -> Result<u16, Error> {
    let Some(text) = value.map(str::trim).filter(|t| !t.is_empty()) else {
        return Ok(0);
    };
    text.parse::<u16>()
        .ok()
        .filter(|&d| d <= MAX_DOMAIN_ID)
        .ok_or_else(|| Error::BadDomain(value.unwrap_or_default().to_owned()))
}

/// The domain id of this process's `ROS_DOMAIN_ID`.
pub fn domain_id_from_env() -> Result<u16, Error> {
    let value = std::env::var_os(DOMAIN_VARIABLE).map(|v| v.to_string_lossy().into_owned());
    domain_id(value.as_deref())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_domain_id_is_0_when_unset_and_refused_outside_0_to_232() {
        assert_eq!(domain_id(None).unwrap(), 0);
        assert_eq!(domain_id(Some("")).unwrap(), 0);
        assert_eq!(domain_id(Some(" 7 ")).unwrap(), 7);
        assert_eq!(domain_id(Some("232")).unwrap(), 232);
        for bad in ["233", "-1", "65536", "one", "1.5"] {
            let error = domain_id(Some(bad)).unwrap_err().to_string();
            assert!(
                error.contains(&format!("ROS_DOMAIN_ID={bad:?}")) && error.contains("0 to 232"),
                "{error}"
            );
        }
    }
}
