//! `skillseg serve` through the binary: a replayed file is recognised in a session that a
//! restarted server still has; the browser's way in is the printed URL, and requests without
//! the token, for another host or from another origin are refused.

mod common;

use common::{path, scratch, simulate_and_train, skillseg, text};
use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `skillseg serve`, killed when dropped.
struct Server {
    child: Child,
    /// `http://127.0.0.1:PORT/?token=TOKEN`, and the session started with it after `#`.
    url: String,
    /// `127.0.0.1:PORT`.
    authority: String,
    /// `name=token`: the cookie the printed URL gave.
    cookie: String,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn serve(args: &[&str]) -> Server {
    let mut command = Command::new(env!("CARGO_BIN_EXE_skillseg"));
    command
        .arg("serve")
        .args(["--addr", "127.0.0.1:0"])
        .args(args);
    start(command)
}

/// Starts a server command, waits for the line with its address and logs in through it, as a
/// browser opening the URL does.
fn start(mut command: Command) -> Server {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let url = line
        .trim()
        .strip_prefix("skillseg live UI: ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_owned();
    let (authority, page) = url
        .strip_prefix("http://")
        .and_then(|rest| rest.split_once('/'))
        .unwrap_or_else(|| panic!("not an http URL: {url}"));
    let authority = authority.to_owned();
    let page = format!("/{}", page.split('#').next().unwrap());
    assert!(page.starts_with("/?token="), "{url}");
    let (status, head, _) = exchange(
        &authority,
        &request("GET", &page, &[("Host", &authority)], ""),
    );
    assert_eq!(status, 303, "{head}");
    let cookie = head
        .lines()
        .find_map(|line| line.strip_prefix("set-cookie: "))
        .unwrap_or_else(|| panic!("no cookie: {head}"));
    assert!(cookie.contains("HttpOnly; SameSite=Strict"), "{cookie}");
    let cookie = cookie.split(';').next().unwrap().to_owned();
    Server {
        child,
        url,
        authority,
        cookie,
    }
}

/// An HTTP/1.1 request with `headers` and `body`.
fn request(method: &str, route: &str, headers: &[(&str, &str)], body: &str) -> String {
    let mut text = format!("{method} {route} HTTP/1.1\r\n");
    for (name, value) in headers {
        text.push_str(&format!("{name}: {value}\r\n"));
    }
    text + &format!(
        "Content-Length: {}\r\nConnection: close\r\n\r\n{body}",
        body.len()
    )
}

/// Sends `request` to `authority`; returns the status, the head and the body of the answer.
fn exchange(authority: &str, request: &str) -> (u16, String, String) {
    let mut stream = TcpStream::connect(authority).unwrap();
    stream.write_all(request.as_bytes()).unwrap();
    let mut response = String::new();
    stream.read_to_string(&mut response).unwrap();
    let (head, body) = response.split_once("\r\n\r\n").unwrap();
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|code| code.parse().ok())
        .unwrap();
    (status, head.to_owned(), body.to_owned())
}

/// GET with the login cookie; returns the body parsed as JSON.
fn get(server: &Server, route: &str) -> serde_json::Value {
    let headers = [
        ("Host", server.authority.as_str()),
        ("Cookie", &server.cookie),
    ];
    let (status, head, body) = exchange(&server.authority, &request("GET", route, &headers, ""));
    assert_eq!(status, 200, "{head}");
    serde_json::from_str(&body).unwrap()
}

#[test]
fn serve_replays_a_file_and_keeps_the_session_across_a_restart() {
    let out = scratch("serve-replay");
    let sessions = out.join("sessions");
    let (data, model, _) = simulate_and_train(
        &out,
        &["--users", "3", "--kinds", "batches,stamping"],
        "1,2",
    );
    let file = data.join("user3-stamping.csv");

    let server = serve(&[
        "--model",
        path(&model),
        "--sessions",
        path(&sessions),
        "--replay",
        path(&file),
        "--speed",
        "200",
    ]);
    let (_, id) = server
        .url
        .split_once('#')
        .expect("the URL names the session");
    let id = id.to_owned();
    let started = Instant::now();
    let view = loop {
        let view = get(&server, &format!("/api/sessions/{id}"));
        if view["live_take"].is_null() && view["takes"][0]["finished"] == true {
            break view;
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no end: {view}"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    let program = view["program"].as_array().unwrap();
    assert!(program.iter().any(|s| s["label"] == "press"), "{view}");
    assert!(program.iter().all(|s| s["stage"] == "final"));
    refuses_what_does_not_belong(&server, &std::fs::read_to_string(&file).unwrap());
    drop(server);

    // With a token file: created private, and the URL has its token.
    let token_file = out.join("token");
    let restarted = serve(&[
        "--model",
        path(&model),
        "--sessions",
        path(&sessions),
        "--token-file",
        path(&token_file),
    ]);
    assert!(!restarted.url.contains('#'));
    let token = std::fs::read_to_string(&token_file).unwrap();
    assert!(
        restarted
            .url
            .ends_with(&format!("/?token={}", token.trim())),
        "{}",
        restarted.url
    );
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&token_file).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600, "{mode:o}");
    }
    let list = get(&restarted, "/api/sessions");
    // Besides the session the checks above recorded into.
    let summary = list
        .as_array()
        .unwrap()
        .iter()
        .find(|summary| summary["id"] == id)
        .unwrap_or_else(|| panic!("{id} not in {list}"));
    assert_eq!(summary["segments"], program.len());
    let again = get(&restarted, &format!("/api/sessions/{id}"));
    assert_eq!(again["program"], view["program"]);
}

/// The checks against a running server: no token, a wrong token, a foreign Host and a
/// cross-origin text/plain replay are refused; the same requests done right work.
fn refuses_what_does_not_belong(server: &Server, csv: &str) {
    let authority = server.authority.as_str();
    let token = server
        .url
        .split("?token=")
        .nth(1)
        .unwrap()
        .split('#')
        .next()
        .unwrap();
    let bearer = format!("Bearer {token}");
    let status = |method: &str, route: &str, headers: &[(&str, &str)], body: &str| {
        exchange(authority, &request(method, route, headers, body)).0
    };
    let host = ("Host", authority);
    assert_eq!(status("GET", "/api/sessions", &[host], ""), 401, "no token");
    let wrong = (
        "Authorization",
        "Bearer 0000000000000000000000000000000000000000",
    );
    assert_eq!(
        status("GET", "/api/sessions", &[host, wrong], ""),
        401,
        "wrong token"
    );
    let right = ("Authorization", bearer.as_str());
    let foreign = ("Host", "evil.example:8080");
    assert_eq!(
        status("GET", "/api/sessions", &[foreign, right], ""),
        403,
        "foreign Host"
    );
    assert_eq!(status("GET", "/api/sessions", &[host, right], ""), 200);

    let json = ("Content-Type", "application/json");
    let (created, _, body) = exchange(
        authority,
        &request("POST", "/api/sessions", &[host, right, json], "{}"),
    );
    assert_eq!(created, 201, "{body}");
    let id = serde_json::from_str::<serde_json::Value>(&body).unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned();
    let replay = format!("/api/sessions/{id}/replay?speed=1000");
    let cookie = ("Cookie", server.cookie.as_str());
    let evil = ("Origin", "http://evil.example");
    let plain = ("Content-Type", "text/plain");
    let refused = status("POST", &replay, &[host, cookie, evil, plain], csv);
    assert!(
        refused == 403 || refused == 415,
        "cross-origin text/plain replay: {refused}"
    );
    assert_eq!(
        status("POST", &replay, &[host, right, plain], csv),
        415,
        "text/plain"
    );
    let own = ("Origin", &*format!("http://{authority}"));
    let csv_type = ("Content-Type", "text/csv");
    assert_eq!(
        status("POST", &replay, &[host, cookie, own, csv_type], csv),
        202
    );
}

#[test]
fn serve_refuses_no_token_beyond_loopback_before_training() {
    let out = scratch("serve-no-token");
    let result = skillseg(&[
        "serve",
        "--addr",
        "0.0.0.0:0",
        "--no-token",
        "--sessions",
        path(&out),
    ]);
    assert_eq!(result.status.code(), Some(2));
    let message = text(&result.stderr);
    assert!(
        message.contains("--no-token is only for a loopback"),
        "{message}"
    );
    assert!(!message.contains("training"), "{message}");
    let result = skillseg(&["serve", "--allow-host", "a:80", "--sessions", path(&out)]);
    assert_eq!(result.status.code(), Some(2), "{}", text(&result.stderr));
}

#[test]
fn serve_refuses_a_bad_replay_file_before_training() {
    let out = scratch("serve-bad-file");
    let file = out.join("bad.csv");
    std::fs::write(&file, "time,x\n1,2\n").unwrap();
    let result = skillseg(&["serve", "--replay", path(&file), "--sessions", path(&out)]);
    assert_eq!(result.status.code(), Some(2));
    let message = text(&result.stderr);
    assert!(message.contains("bad.csv"), "{message}");
    assert!(!message.contains("training"), "{message}");
}

#[test]
fn demo_live_streams_the_simulated_demonstration_into_a_saved_session() {
    let out = scratch("demo-live");
    let mut command = Command::new(env!("CARGO_BIN_EXE_skillseg"));
    command
        .args(["demo", "--live", "--addr", "127.0.0.1:0", "--user", "5"])
        .env("SKILLSEG_CACHE", out.join("cache"))
        .current_dir(&out);
    let server = start(command);
    let (_, id) = server
        .url
        .split_once('#')
        .expect("the URL names the live session");
    let id = id.to_owned();
    // The demonstration plays at real time: watch it grow for a few seconds.
    let accepted = |view: &serde_json::Value| view["takes"][0]["accepted"].as_u64().unwrap_or(0);
    let started = Instant::now();
    let first = loop {
        let view = get(&server, &format!("/api/sessions/{id}"));
        if accepted(&view) >= 50 {
            break view;
        }
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "nothing recorded: {view}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert_eq!(first["live_take"], 0, "{first}");
    assert!(
        first["takes"][0]["source"]
            .as_str()
            .is_some_and(|source| source.contains("user5")),
        "{first}"
    );
    std::thread::sleep(Duration::from_millis(1500));
    let later = get(&server, &format!("/api/sessions/{id}"));
    assert!(accepted(&later) >= accepted(&first) + 50, "{later}");
    // The session lives where the command was started.
    assert!(
        out.join("skillseg-sessions")
            .join(&id)
            .join("session.json")
            .is_file()
    );
}

/// Runs the test `name` of this binary again inside a network namespace of its own with only
/// a loopback interface that carries multicast, as DDS discovery needs (the sandbox's `lo`
/// has no MULTICAST flag, and discovery must not go out on any other interface). Returns
/// false where such a namespace cannot be made (not root, no `unshare` or `ip`): the caller
/// skips, except under `CI=true` or `SKILLSEG_ROS2_LIVE=require`.
#[cfg(feature = "ros2-live")]
fn in_loopback_namespace(name: &str) -> bool {
    let script = "ip link set lo up && ip link set lo multicast on && \
                  ip route add 224.0.0.0/4 dev lo && exec \"$0\" \"$@\"";
    let output = Command::new("unshare")
        .args(["--net", "sh", "-c", script])
        .arg(std::env::current_exe().unwrap())
        .args(["--exact", name, "--nocapture", "--test-threads=1"])
        .env("SKILLSEG_IN_NETNS", "1")
        .output();
    let required = std::env::var("CI").is_ok_and(|v| v == "true")
        || std::env::var("SKILLSEG_ROS2_LIVE").is_ok_and(|v| v == "require");
    match output {
        Ok(output) if output.status.success() => {
            let stdout = text(&output.stdout);
            // The inner run must have run the test, not filtered it away.
            assert!(stdout.contains("1 passed"), "{stdout}");
            println!("{stdout}");
            true
        }
        Ok(output) if text(&output.stdout).contains("running 1 test") => panic!(
            "the test failed in its network namespace:\n{}\n{}",
            text(&output.stdout),
            text(&output.stderr)
        ),
        failed => {
            let why = match failed {
                Ok(output) => text(&output.stderr),
                Err(err) => err.to_string(),
            };
            assert!(!required, "cannot make a network namespace: {why}");
            eprintln!("skipped: cannot make a network namespace for DDS over loopback: {why}");
            false
        }
    }
}

/// A simulated demonstration published on the default topics over loopback DDS, as a robot
/// would (the pose at 100 Hz and the joints at 30 Hz on their own clocks, 4 times real time):
/// `serve --ros2` records it into a session whose program is the CSV's task, and publishes the
/// same task on /skillseg/task.
#[cfg(feature = "ros2-live")]
#[test]
fn serve_ros2_records_live_topics_and_publishes_the_task() {
    use skillseg_ros2::live::{self, LiveOptions, wire};
    use skillseg_ros2::messages;

    const NAME: &str = "serve_ros2_records_live_topics_and_publishes_the_task";
    if std::env::var("SKILLSEG_IN_NETNS").is_err() {
        in_loopback_namespace(NAME);
        return;
    }
    let out = scratch("serve-ros2");
    let (data, model, _) = simulate_and_train(&out, &["--users", "1", "--kinds", "stamping"], "1");
    let csv = data.join("user1-stamping.csv");
    let demo = skillseg_io::read_demonstration(&csv).unwrap();
    let printed = common::run_ok(&["segment", path(&csv), "--model", path(&model), "--json"]);
    let labels = |task: &serde_json::Value| -> Vec<String> {
        let segments = task["segments"].as_array().or(task.as_array()).unwrap();
        segments
            .iter()
            .map(|s| s["label"].as_str().unwrap().to_owned())
            .collect()
    };
    let expected = labels(&serde_json::from_str(&printed).unwrap());
    assert!(expected.len() > 5, "{expected:?}");
    println!("the CSV's task: {}", expected.join(" "));

    let server = serve(&[
        "--model",
        path(&model),
        "--sessions",
        path(&out.join("sessions")),
        "--ros2",
        "--ros2-idle",
        "1",
        "--publish-task",
    ]);

    let options = LiveOptions {
        node_name: "simulated_robot".into(),
        ..LiveOptions::default()
    };
    let (_context, mut node) = live::node(&options).unwrap();
    let wrench =
        live::publisher::<wire::WrenchStamped>(&mut node, "/wrench", messages::WRENCH_STAMPED)
            .unwrap();
    let pose = live::publisher::<wire::PoseStamped>(&mut node, "/ee_pose", messages::POSE_STAMPED)
        .unwrap();
    let joints = live::publisher::<wire::JointState>(
        &mut node,
        "/gripper/joint_states",
        messages::JOINT_STATE,
    )
    .unwrap();
    let state = live::publisher::<wire::Int8>(&mut node, "/gripper/state", messages::INT8).unwrap();
    let (_, tasks) =
        live::subscription::<wire::RosString>(&mut node, live::TASK_TOPIC, messages::STRING)
            .unwrap();
    // Discovery: every topic matched with the server's subscriptions.
    let started = Instant::now();
    while wrench.get_subscription_count(&node) == 0
        || pose.get_subscription_count(&node) == 0
        || joints.get_subscription_count(&node) == 0
        || state.get_subscription_count(&node) == 0
    {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no DDS discovery"
        );
        std::thread::sleep(Duration::from_millis(20));
    }

    const ORIGIN_NS: i64 = 1_700_000_000_000_000_000;
    const SPEED: f64 = 4.0;
    let samples = demo.samples();
    let stamp = |time: f64| ORIGIN_NS + ((time - samples[0].time) * 1e9).round() as i64;
    let (mut next_pose, mut next_joints) = (samples[0].time + 0.003, samples[0].time + 0.003);
    let clock = Instant::now();
    for (index, sample) in samples.iter().enumerate() {
        let due = Duration::from_secs_f64((sample.time - samples[0].time) / SPEED);
        if let Some(wait) = due.checked_sub(clock.elapsed()) {
            std::thread::sleep(wait);
        }
        // The pose and the joints on their own clocks, from the samples around their stamps.
        let previous = &samples[index.saturating_sub(1)];
        let between = |time: f64| {
            let span = sample.time - previous.time;
            let fraction = if span > 0.0 {
                ((time - previous.time) / span).clamp(0.0, 1.0)
            } else {
                1.0
            };
            (
                previous.position.lerp(&sample.position, fraction),
                previous.rotation().slerp(&sample.rotation(), fraction),
                previous.gripper_width + (sample.gripper_width - previous.gripper_width) * fraction,
            )
        };
        while next_pose <= sample.time {
            let (position, rotation, _) = between(next_pose);
            let q = rotation.into_inner();
            pose.publish(wire::PoseStamped {
                header: wire::Header::new(stamp(next_pose), "base"),
                pose: wire::Pose {
                    position: [position.x, position.y, position.z].into(),
                    orientation: wire::Quaternion {
                        x: q.i,
                        y: q.j,
                        z: q.k,
                        w: q.w,
                    },
                },
            })
            .unwrap();
            next_pose += 0.01;
        }
        while next_joints <= sample.time {
            let (_, _, width) = between(next_joints);
            joints
                .publish(wire::JointState {
                    header: wire::Header::new(stamp(next_joints), ""),
                    name: vec!["left".into(), "right".into()],
                    position: vec![width / 2.0, width / 2.0],
                    ..wire::JointState::default()
                })
                .unwrap();
            next_joints += 1.0 / 30.0;
        }
        if index == 0 || previous.gripper_state != sample.gripper_state {
            state
                .publish(wire::Int8 {
                    data: sample.gripper_state.code(),
                })
                .unwrap();
        }
        wrench
            .publish(wire::WrenchStamped {
                header: wire::Header::new(stamp(sample.time), "ft_sensor"),
                wrench: wire::Wrench {
                    force: <[f64; 3]>::from(sample.force).into(),
                    torque: <[f64; 3]>::from(sample.torque).into(),
                },
            })
            .unwrap();
    }

    // The recording ends a second after the last wrench.
    let started = Instant::now();
    let view = loop {
        let list = get(&server, "/api/sessions");
        let recorded = list
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["name"] == "ROS 2 /wrench #1");
        if let Some(summary) = recorded {
            let id = summary["id"].as_str().unwrap();
            let view = get(&server, &format!("/api/sessions/{id}"));
            if view["live_take"].is_null() && view["takes"][0]["finished"] == true {
                break view;
            }
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no recording: {list}"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    let accepted = view["takes"][0]["accepted"].as_u64().unwrap_or_default();
    let program: Vec<String> = view["program"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["label"].as_str().unwrap().to_owned())
        .collect();
    assert_eq!(program, expected, "{accepted} of {} samples", demo.len());

    // The last task published is the session's.
    let mut last = None;
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(5) {
        while let Ok(Some((message, _))) = tasks.take() {
            last = Some(message.data);
        }
        if last
            .as_deref()
            .is_some_and(|json| labels(&serde_json::from_str(json).unwrap()) == expected)
        {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let last = last.expect("a task on /skillseg/task");
    assert_eq!(
        labels(&serde_json::from_str(&last).unwrap()),
        expected,
        "{last}"
    );
}
