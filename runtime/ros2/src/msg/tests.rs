use super::*;
use frames::DirectionGrid;

fn command(v_cm_s: f64, omega_rad_s: f64) -> MotorCommand {
    MotorCommand {
        v_cm_s,
        omega_rad_s,
        ..MotorCommand::default()
    }
}

#[test]
fn a_twist_is_a_cdr_header_and_six_little_endian_doubles_in_metres_and_counter_clockwise_radians() {
    let bytes = to_cdr(&Twist::of_command(&command(25.0, 0.5)));
    assert_eq!(&bytes[..4], &CDR_LE_HEADER);
    assert_eq!(bytes.len(), 4 + 6 * 8);
    let doubles: Vec<f64> = bytes[4..]
        .chunks(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    // 25 cm/s forward; 0.5 rad/s clockwise is -0.5 counter-clockwise about z (up).
    assert_eq!(doubles, [0.25, 0.0, 0.0, 0.0, 0.0, -0.5]);
}

#[test]
fn a_twist_gives_back_the_command_it_was_made_of() {
    let (v, omega) = Twist::of_command(&command(-12.5, -0.25)).to_v_omega();
    assert_eq!((v, omega), (-12.5, -0.25));
}

#[test]
fn every_message_reads_back_from_its_cdr_bytes() {
    let pose = PoseFrame {
        x_cm: 150.0,
        y_cm: -40.0,
        heading_rad: 0.3,
        ..PoseFrame::default()
    };
    let stamp = Time::from_ns(3_250_000_000);
    let c = command(20.0, 0.1);
    let mut sensors = SensorFrame::empty(DirectionGrid::new(8).unwrap(), 80.0);
    sensors.ranges_cm[4] = 33.0;

    let scan = LaserScan::of_sensors(&sensors, stamp, 0.05, 80.0);
    assert_eq!(from_cdr::<LaserScan>(&to_cdr(&scan)), Some(scan));
    let odom = Odometry::of_pose(&pose, &c, stamp);
    assert_eq!(from_cdr::<Odometry>(&to_cdr(&odom)), Some(odom));
    let tf = TfMessage::of_pose(&pose, stamp);
    assert_eq!(from_cdr::<TfMessage>(&to_cdr(&tf)), Some(tf));
    let event = StringMsg {
        data: r#"{"kind":"arrival"}"#.to_owned(),
    };
    assert_eq!(from_cdr::<StringMsg>(&to_cdr(&event)), Some(event));
    let log = Log {
        stamp,
        level: Log::WARN,
        name: "pfnav".to_owned(),
        msg: "avoid restarted".to_owned(),
        ..Log::default()
    };
    assert_eq!(from_cdr::<Log>(&to_cdr(&log)), Some(log));
}

#[test]
fn a_covariance_is_36_doubles_without_a_length() {
    let a = to_cdr(&PoseWithCovariance::default());
    // Pose: 7 doubles; covariance: 36 doubles; no u32 length anywhere.
    assert_eq!(a.len(), 4 + (7 + 36) * 8);
}

#[test]
fn a_cdr_string_carries_its_length_with_the_terminating_nul() {
    let bytes = to_cdr(&StringMsg {
        data: "abc".to_owned(),
    });
    assert_eq!(&bytes[4..], &[4, 0, 0, 0, b'a', b'b', b'c', 0]);
}

#[test]
fn bytes_without_the_cdr_le_header_are_refused() {
    let mut bytes = to_cdr(&Twist::default());
    bytes[1] = 0x00; // CDR_BE
    assert_eq!(from_cdr::<Twist>(&bytes), None);
    assert_eq!(from_cdr::<Twist>(&bytes[..3]), None);
}

#[test]
fn the_scan_starts_behind_and_turns_counter_clockwise_with_the_front_at_its_middle() {
    let grid = DirectionGrid::new(8).unwrap();
    let mut sensors = SensorFrame::empty(grid, 80.0);
    // PSD i points at θ_i = -π + 2πi/8 clockwise: 0 behind, 4 the front, 6 to the right
    // (θ = π/2 clockwise), 2 to the left.
    sensors.ranges_cm[0] = 10.0;
    sensors.ranges_cm[4] = 40.0;
    sensors.ranges_cm[6] = 60.0;
    sensors.ranges_cm[2] = 20.0;
    let scan = LaserScan::of_sensors(&sensors, Time::default(), 0.05, 80.0);
    assert_eq!(scan.ranges.len(), 8);
    assert_eq!(scan.angle_min, -PI as f32);
    assert!((scan.angle_increment - (PI / 4.0) as f32).abs() < 1e-7);
    let angle = |j: usize| scan.angle_min + scan.angle_increment * j as f32;
    let at = |a: f32| {
        let j = (0..8).find(|&j| (angle(j) - a).abs() < 1e-5).unwrap();
        scan.ranges[j]
    };
    assert_eq!(at(-PI as f32), 0.10);
    assert_eq!(at(0.0), 0.40);
    // Counter-clockwise positive: the left is +π/2, the right -π/2.
    assert_eq!(at((PI / 2.0) as f32), 0.20);
    assert_eq!(at((-PI / 2.0) as f32), 0.60);
    assert!((scan.angle_max - (3.0 * PI / 4.0) as f32).abs() < 1e-6);
    assert_eq!(scan.header.frame_id, BASE_FRAME);
}

#[test]
fn a_psd_that_sees_nothing_in_reach_is_infinite_in_the_scan() {
    let mut sensors = SensorFrame::empty(DirectionGrid::new(16).unwrap(), 80.0);
    sensors.ranges_cm[8] = 79.9;
    let scan = LaserScan::of_sensors(&sensors, Time::default(), 0.05, 80.0);
    assert_eq!(scan.ranges[8], 0.799);
    assert_eq!(scan.ranges.iter().filter(|r| r.is_infinite()).count(), 15);
    assert_eq!(scan.range_max, 0.8);
}

#[test]
fn north_is_a_quarter_turn_counter_clockwise_from_east() {
    assert!((yaw_of_heading(0.0) - PI / 2.0).abs() < 1e-12);
    // East: heading π/2 clockwise from north is yaw 0.
    assert!(yaw_of_heading(PI / 2.0).abs() < 1e-12);
    // West: heading -π/2 is yaw π (or -π).
    assert!((yaw_of_heading(-PI / 2.0).abs() - PI).abs() < 1e-12);
    let q = Quaternion::yaw(yaw_of_heading(0.3));
    assert!((q.to_yaw() - (PI / 2.0 - 0.3)).abs() < 1e-12);
}

#[test]
fn odometry_and_tf_put_base_link_in_odom_at_the_simulators_pose_in_metres() {
    let pose = PoseFrame {
        x_cm: 250.0,
        y_cm: 120.0,
        heading_rad: PI / 2.0,
        ..PoseFrame::default()
    };
    let stamp = Time::from_ns(1_500_000_000);
    let odom = Odometry::of_pose(&pose, &command(10.0, 0.0), stamp);
    assert_eq!(odom.header.frame_id, ODOM_FRAME);
    assert_eq!(odom.child_frame_id, BASE_FRAME);
    assert_eq!(
        odom.header.stamp,
        Time {
            sec: 1,
            nanosec: 500_000_000
        }
    );
    assert_eq!(
        (odom.pose.pose.position.x, odom.pose.pose.position.y),
        (2.5, 1.2)
    );
    assert!(odom.pose.pose.orientation.to_yaw().abs() < 1e-12);
    assert_eq!(odom.twist.twist.linear.x, 0.1);
    let tf = TfMessage::of_pose(&pose, stamp);
    let t = &tf.transforms[0];
    assert_eq!(
        (t.header.frame_id.as_str(), t.child_frame_id.as_str()),
        (ODOM_FRAME, BASE_FRAME)
    );
    assert_eq!(
        (t.transform.translation.x, t.transform.translation.y),
        (2.5, 1.2)
    );
}

/// The `.msg` text of every nested type, once: each message's DEFINITION repeats the ones it
/// uses, and every copy must be this text.
const NESTED: [(&str, &str); 11] = [
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"),
    (
        "std_msgs/Header",
        "builtin_interfaces/Time stamp\nstring frame_id\n",
    ),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n"),
    (
        "geometry_msgs/Quaternion",
        "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n",
    ),
    ("geometry_msgs/Twist", "Vector3  linear\nVector3  angular\n"),
    (
        "geometry_msgs/Pose",
        "Point position\nQuaternion orientation\n",
    ),
    (
        "geometry_msgs/PoseWithCovariance",
        "Pose pose\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/TwistWithCovariance",
        "Twist twist\nfloat64[36] covariance\n",
    ),
    (
        "geometry_msgs/Transform",
        "Vector3 translation\nQuaternion rotation\n",
    ),
    (
        "geometry_msgs/TransformStamped",
        "std_msgs/Header header\nstring child_frame_id\nTransform transform\n",
    ),
];

const SEPARATOR: &str =
    "================================================================================\n";

fn sections(definition: &str) -> Vec<(String, String)> {
    definition
        .split(SEPARATOR)
        .skip(1)
        .map(|s| {
            let (first, rest) = s.split_once('\n').unwrap();
            (
                first.strip_prefix("MSG: ").unwrap().to_owned(),
                rest.to_owned(),
            )
        })
        .collect()
}

#[test]
fn every_nested_definition_is_the_one_text_of_its_type_and_each_is_given_once() {
    let definitions = [
        Twist::DEFINITION,
        LaserScan::DEFINITION,
        Odometry::DEFINITION,
        TfMessage::DEFINITION,
        StringMsg::DEFINITION,
        Log::DEFINITION,
        Imu::DEFINITION,
        Landmark::DEFINITION,
    ];
    let mut seen = 0;
    for definition in definitions {
        let nested = sections(definition);
        let mut names: Vec<&str> = nested.iter().map(|(n, _)| n.as_str()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(
            names.len(),
            nested.len(),
            "a type given twice in {definition}"
        );
        for (name, text) in nested {
            let want = NESTED.iter().find(|(n, _)| *n == name);
            assert_eq!(want.map(|(_, t)| *t), Some(text.as_str()), "{name}");
            seen += 1;
        }
    }
    assert!(seen >= 21);
}

#[test]
fn the_landmark_definition_is_its_checked_in_msg_file_then_the_types_it_uses() {
    let file = include_str!("../../msg/Landmark.msg");
    let rest = Landmark::DEFINITION
        .strip_prefix(file)
        .expect("Landmark::DEFINITION begins with runtime/ros2/msg/Landmark.msg");
    let sections: Vec<&str> = rest
        .split("================================================================================\n")
        .collect();
    assert_eq!(sections[0], "", "{rest}");
    assert!(sections[1].starts_with("MSG: std_msgs/Header\n"), "{rest}");
    assert!(
        sections[2].starts_with("MSG: builtin_interfaces/Time\n"),
        "{rest}"
    );
    assert_eq!(Landmark::TYPE, "pfnav_msgs/msg/Landmark");
    // The constants the file declares are the frames'.
    assert!(file.contains(&format!("uint8 NONE={}\n", LandmarkId::NONE.0)));
    assert!(file.contains(&format!(
        "uint8 SECTOR_ABOVE={}\n",
        LandmarkReading::SECTOR_ABOVE
    )));
}

#[test]
fn a_landmark_message_is_a_header_then_three_bytes_and_gives_back_its_reading() {
    let stamp = Time::from_ns(1_500_000_000);
    let reading = LandmarkReading {
        id: LandmarkId(11),
        sector: 2,
        ..LandmarkReading::NOTHING
    };
    let message = Landmark::of_reading(&reading, stamp);
    let bytes = to_cdr(&message);
    // Time (8), "base_link" with its length and NUL (4 + 10), then id, sector, near.
    assert_eq!(bytes.len(), 4 + 8 + 4 + 10 + 3);
    assert_eq!(&bytes[bytes.len() - 3..], &[11, 2, 0]);
    assert_eq!(from_cdr::<Landmark>(&bytes), Some(message.clone()));
    assert_eq!(message.to_reading(), Some(reading));
    // Every receiver, near or not, and nothing heard.
    for sector in 0..=LandmarkReading::SECTOR_ABOVE {
        for near in [0, 1] {
            let reading = LandmarkReading {
                id: LandmarkId(3),
                sector,
                near,
                ..LandmarkReading::NOTHING
            };
            let back = Landmark::of_reading(&reading, stamp).to_reading();
            assert_eq!(back, Some(reading));
        }
    }
    let nothing = Landmark::of_reading(&LandmarkReading::NOTHING, stamp);
    assert_eq!(nothing.id, Landmark::NONE);
    assert_eq!(nothing.to_reading(), Some(LandmarkReading::NOTHING));
    // No landmark whatever the rest says; a receiver that does not exist is no reading.
    let odd = Landmark {
        id: Landmark::NONE,
        sector: 200,
        near: true,
        ..Landmark::default()
    };
    assert_eq!(odd.to_reading(), Some(LandmarkReading::NOTHING));
    let bad = Landmark {
        id: 4,
        sector: LandmarkReading::SECTOR_ABOVE + 1,
        ..Landmark::default()
    };
    assert_eq!(bad.to_reading(), None);
}

#[test]
fn an_imu_message_reads_back_and_its_covariances_are_nine_doubles_without_a_length() {
    let imu = Imu {
        header: Header {
            stamp: Time::from_ns(42),
            frame_id: "imu_link".to_owned(),
        },
        orientation: Quaternion::yaw(0.7),
        orientation_covariance: [0.5; 9],
        angular_velocity: Vector3 {
            z: 0.1,
            ..Vector3::default()
        },
        linear_acceleration: Vector3 {
            z: 9.81,
            ..Vector3::default()
        },
        ..Imu::default()
    };
    let bytes = to_cdr(&imu);
    // Time (8) and "imu_link" (4 + 9), padded to 8; then 4 + 3 × 9 + 2 × 3 doubles.
    assert_eq!(bytes.len(), 4 + 24 + (4 + 27 + 6) * 8);
    assert_eq!(from_cdr::<Imu>(&bytes), Some(imu));
}
