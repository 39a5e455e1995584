//! The live view: a run with `--foxglove` on a free port, watched by a real
//! WebSocket client speaking Foxglove's protocol (`foxglove.sdk.v1`: the server advertises its
//! channels as JSON, the client subscribes by channel id, messages come as binary frames of
//! opcode 1, subscription id, log time and the protobuf message). The poses it receives must be
//! the run's own, as its record has them at the same tick.

use super::{pfnav, shm_files_of};
use serde_json::{Value, json};
use std::net::TcpListener;
use std::time::{Duration, Instant};
use tungstenite::client::IntoClientRequest;
use tungstenite::{Message, stream::MaybeTlsStream};

type Socket = tungstenite::WebSocket<MaybeTlsStream<std::net::TcpStream>>;

/// A port nobody listens on now (the kernel's choice).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// Connects to the Foxglove server on `port`, retrying while the run starts.
fn connect(port: u16, timeout: Duration) -> Socket {
    let deadline = Instant::now() + timeout;
    loop {
        let mut request = format!("ws://127.0.0.1:{port}")
            .into_client_request()
            .unwrap();
        request
            .headers_mut()
            .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
        match tungstenite::connect(request) {
            Ok((mut socket, _)) => {
                if let MaybeTlsStream::Plain(stream) = socket.get_mut() {
                    stream
                        .set_read_timeout(Some(Duration::from_millis(500)))
                        .unwrap();
                }
                return socket;
            }
            Err(error) => {
                assert!(
                    Instant::now() < deadline,
                    "no Foxglove server on port {port}: {error}"
                );
                std::thread::sleep(Duration::from_millis(50));
            }
        }
    }
}

#[test]
fn a_run_with_foxglove_serves_the_pose_of_every_tick_it_shows_to_a_websocket_client() {
    watch_a_run("--realtime");
}

#[test]
fn an_in_process_run_with_foxglove_serves_its_poses_too() {
    watch_a_run("--in-process");
}

/// Runs `small` in `mode` with `--foxglove` and `--record`, watches it with a WebSocket client
/// and checks the poses it shows against the record.
fn watch_a_run(mode: &str) {
    let dir = std::env::temp_dir().join(format!("pfnav-foxglove-{}{mode}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record_path = dir.join("run.pfrec");
    let port = free_port();
    let addr = format!("127.0.0.1:{port}");
    let run = pfnav(&[
        "run",
        "small",
        mode,
        "--foxglove",
        &addr,
        "--record",
        record_path.to_str().unwrap(),
        "--json",
    ]);
    let mut socket = connect(port, Duration::from_secs(60));

    // The first advertisement, which the server sends on connection (the client connects as
    // soon as the server listens, before the run starts), already holds the pose channel and
    // every module's: the channels exist before any client can connect, so none is advertised
    // to a client that could subscribe before the server has recorded it as the client's.
    // Subscribe to the pose and to Avoid.
    let deadline = Instant::now() + Duration::from_secs(30);
    let advertised = loop {
        assert!(Instant::now() < deadline, "no channel was ever advertised");
        let Ok(Message::Text(text)) = socket.read() else {
            continue;
        };
        let message: Value = serde_json::from_str(&text).unwrap();
        if message["op"] == "advertise" {
            break message["channels"].as_array().unwrap().clone();
        }
    };
    let channel = advertised
        .iter()
        .find(|c| c["topic"] == "/pose")
        .unwrap_or_else(|| panic!("/pose is not in the first advertisement: {advertised:?}"));
    assert_eq!(channel["schemaName"], "foxglove.PoseInFrame");
    assert_eq!(channel["encoding"], "protobuf");
    let pose_channel = channel["id"].as_u64().unwrap();
    let module_channel = |topic: &str| {
        advertised
            .iter()
            .find(|c| c["topic"] == topic)
            .unwrap_or_else(|| panic!("{topic} is not in the first advertisement: {advertised:?}"))
            ["id"]
            .as_u64()
            .unwrap()
    };
    let avoid_channel = module_channel("/modules/avoid");
    module_channel("/modules/compass");
    module_channel("/modules/mapnavi");
    let subscribe = json!({
        "op": "subscribe",
        "subscriptions": [
            { "id": 7, "channelId": pose_channel },
            { "id": 8, "channelId": avoid_channel },
        ],
    });
    socket
        .send(Message::Text(subscribe.to_string().into()))
        .unwrap();

    // Poses, with their log times, until the run ends and the server goes.
    let mut poses = Vec::new();
    let mut avoid_frames = 0;
    let mut why = String::from("the socket stayed open 60 s");
    let mut statuses = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(60);
    while Instant::now() < deadline {
        match socket.read() {
            Ok(Message::Binary(data)) => {
                assert_eq!(data[0], 1, "opcode 1: message data");
                let subscription = u32::from_le_bytes(data[1..5].try_into().unwrap());
                if subscription == 8 {
                    avoid_frames += 1;
                    continue;
                }
                assert_eq!(subscription, 7);
                let log_time = u64::from_le_bytes(data[5..13].try_into().unwrap());
                let pose =
                    <foxglove::messages::PoseInFrame as foxglove::Decode>::decode(&data[13..])
                        .unwrap();
                poses.push((log_time, pose));
            }
            // The server's statuses say why it refused a subscription, if it did.
            Ok(Message::Text(text)) => {
                let message: Value = serde_json::from_str(&text).unwrap();
                if message["op"] == "status" {
                    statuses.push(message["message"].to_string());
                }
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(error) => {
                why = format!("the socket ended: {error}");
                break;
            }
        }
    }
    let output = run.wait_with_timeout(Duration::from_secs(120));
    let summary: Value = serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "no JSON summary ({e}): {}",
            String::from_utf8_lossy(&output.stderr)
        )
    });
    assert_eq!(summary["reached_goal"], true, "{summary}");
    if let Some(run_id) = summary["run_id"].as_str() {
        assert!(shm_files_of(run_id).is_empty());
    }

    // Each pose shown is the run's pose at its tick, as recorded.
    let record = record::Record::read(&record_path).unwrap();
    let start = record.header.start_unix_ns;
    assert!(start > 1_600_000_000_000_000_000, "a real start time");
    let recorded: std::collections::BTreeMap<u64, record::PoseRecord> = record
        .ticks()
        .filter_map(|t| t.pose.map(|p| (t.tick, p)))
        .collect();
    // The run's summary says whether the viewer's process was restarted (which closes the
    // socket) and how long the run took.
    assert!(
        poses.len() >= 20,
        "only {} poses received ({why}; the server's statuses: {statuses:?}); the run: {summary}",
        poses.len()
    );
    assert!(
        avoid_frames >= 20,
        "only {avoid_frames} Avoid frames received ({why}; the server's statuses: {statuses:?})"
    );
    let mut matched = 0;
    for (log_time, message) in &poses {
        let tick = (log_time.saturating_sub(start) as f64 / 50e6).round() as u64;
        let Some(truth) = recorded.get(&tick) else {
            continue;
        };
        let position = message.pose.unwrap().position.unwrap();
        assert_eq!(message.frame_id, "world");
        assert!(
            (position.x - truth.x_cm / 100.0).abs() < 1e-9
                && (position.y - truth.y_cm / 100.0).abs() < 1e-9,
            "tick {tick}: shown ({}, {}) m, recorded ({}, {}) cm",
            position.x,
            position.y,
            truth.x_cm,
            truth.y_cm
        );
        matched += 1;
    }
    assert!(
        matched >= 20,
        "{matched} of {} poses matched a tick",
        poses.len()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
