//! The trajectory hash: one value that says whether two runs drove the same path, bit for bit.

/// A running FNV-1a hash of a pose sequence: two runs with the same hash drove the same
/// trajectory, bit for bit. Written by hand because it is five lines and must never change
/// between versions (a hash in a record has to mean the same thing next year).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrajectoryHash(u64);

impl Default for TrajectoryHash {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl TrajectoryHash {
    /// Folds one pose (x, y in cm, heading in rad) into the hash.
    pub fn push(&mut self, x_cm: f64, y_cm: f64, heading_rad: f64) {
        for value in [x_cm, y_cm, heading_rad] {
            for byte in value.to_bits().to_le_bytes() {
                self.0 ^= u64::from(byte);
                self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
            }
        }
    }

    /// The hash so far.
    pub fn value(self) -> u64 {
        self.0
    }
}

impl From<u64> for TrajectoryHash {
    /// A hash as frames carry it (`trajectory_hash` fields).
    fn from(value: u64) -> Self {
        Self(value)
    }
}

impl std::fmt::Display for TrajectoryHash {
    /// Sixteen lower-case hex digits: how summaries, records and JSON write a hash.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{:016x}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hash_of_no_pose_is_fnv_1as_offset_and_it_prints_as_sixteen_hex_digits() {
        assert_eq!(TrajectoryHash::default().value(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(TrajectoryHash::default().to_string(), "cbf29ce484222325");
        assert_eq!(TrajectoryHash::from(0xab).to_string(), "00000000000000ab");
    }

    #[test]
    fn every_pose_and_its_order_change_the_hash() {
        let mut a = TrajectoryHash::default();
        a.push(1.0, 2.0, 0.5);
        a.push(3.0, 4.0, 0.0);
        let mut b = TrajectoryHash::default();
        b.push(3.0, 4.0, 0.0);
        b.push(1.0, 2.0, 0.5);
        assert_ne!(a, b);
        let mut c = TrajectoryHash::default();
        c.push(1.0, 2.0, 0.5);
        c.push(3.0, 4.0, 0.0);
        assert_eq!(a, c);
        // A change in the last bit of one coordinate is another trajectory.
        let mut d = TrajectoryHash::default();
        d.push(1.0, 2.0, 0.5);
        d.push(3.0, f64::from_bits(4.0f64.to_bits() + 1), 0.0);
        assert_ne!(a, d);
    }
}
