//! Who may use the server: the token, the Host and Origin checks, the media types of the
//! recording routes and the idle timeout, in process; HTTPS and the printed URL over TCP.

mod common;

use axum::body::Body;
use axum::http::{Request, StatusCode, header};
use common::*;
use skillseg_server::routes::router;
use skillseg_server::{Guard, Server, ServerConfig, Token};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tower::ServiceExt;

/// A request with only the headers given: no token, Host or media type unless listed.
fn bare(method: &str, uri: &str, headers: &[(&str, &str)], body: impl Into<Body>) -> Request<Body> {
    let mut builder = Request::builder().method(method).uri(uri);
    for (name, value) in headers {
        builder = builder.header(*name, *value);
    }
    builder.body(body.into()).unwrap()
}

const BEARER: (&str, &str) = ("authorization", "Bearer test-token-0123456789");
const HOST_HEADER: (&str, &str) = ("host", HOST);

#[tokio::test]
async fn the_api_needs_the_token_as_a_bearer_header_or_the_login_cookie() {
    let app = guarded(hub(&scratch("access-token")));
    for (headers, expected) in [
        (vec![HOST_HEADER], StatusCode::UNAUTHORIZED),
        (
            vec![
                HOST_HEADER,
                ("authorization", "Bearer test-token-0123456780"),
            ],
            StatusCode::UNAUTHORIZED,
        ),
        (
            vec![HOST_HEADER, ("authorization", "Basic dGVzdDp0ZXN0")],
            StatusCode::UNAUTHORIZED,
        ),
        (vec![HOST_HEADER, BEARER], StatusCode::OK),
        (
            vec![
                HOST_HEADER,
                ("cookie", "skillseg-token-8080=test-token-0123456789"),
            ],
            StatusCode::OK,
        ),
        // The cookie of a server on another port of this host is not ours.
        (
            vec![
                HOST_HEADER,
                ("cookie", "skillseg-token-9090=test-token-0123456789"),
            ],
            StatusCode::UNAUTHORIZED,
        ),
    ] {
        for route in ["/api/info", "/api/sessions", "/api/sessions/x/program.json"] {
            let response = app
                .clone()
                .oneshot(bare("GET", route, &headers, Body::empty()))
                .await
                .unwrap();
            let status = response.status();
            let wanted = match (expected, route) {
                (StatusCode::OK, "/api/sessions/x/program.json") => StatusCode::NOT_FOUND,
                _ => expected,
            };
            assert_eq!(status, wanted, "{route} with {headers:?}");
            if status == StatusCode::UNAUTHORIZED {
                assert!(response.headers().contains_key(header::WWW_AUTHENTICATE));
            }
        }
    }
    // Nothing is created or recorded without the token either.
    let (status, body) = send(
        &app,
        bare(
            "POST",
            "/api/sessions",
            &[HOST_HEADER, ("content-type", "application/json")],
            "{}",
        ),
    )
    .await;
    assert_eq!(status, StatusCode::UNAUTHORIZED);
    assert!(
        body["error"].as_str().unwrap().contains("?token="),
        "{body}"
    );
    let (_, list) = call(&app, "GET", "/api/sessions", Body::empty()).await;
    assert_eq!(list, serde_json::json!([]));
}

#[tokio::test]
async fn the_page_loads_without_the_token_and_logs_in_with_it() {
    let app = guarded(hub(&scratch("access-login")));
    for path in ["/", "/app.js", "/app.css"] {
        let response = app
            .clone()
            .oneshot(bare("GET", path, &[HOST_HEADER], Body::empty()))
            .await
            .unwrap();
        assert_eq!(response.status(), StatusCode::OK, "{path}");
        assert_eq!(response.headers()["x-content-type-options"], "nosniff");
        assert!(!response.headers().contains_key(header::SET_COOKIE));
    }
    // The page says how to get in.
    let page = app
        .clone()
        .oneshot(bare("GET", "/", &[HOST_HEADER], Body::empty()))
        .await
        .unwrap();
    assert_eq!(
        page.headers()["content-security-policy"],
        "frame-ancestors 'none'"
    );
    let html = http_body_util::BodyExt::collect(page.into_body())
        .await
        .unwrap()
        .to_bytes();
    assert!(String::from_utf8_lossy(&html).contains("id=\"login\""));

    // The right token: a cookie for this port, and on to the page without the token.
    let login = app
        .clone()
        .oneshot(bare(
            "GET",
            &format!("/?token={TOKEN}"),
            &[HOST_HEADER],
            Body::empty(),
        ))
        .await
        .unwrap();
    assert_eq!(login.status(), StatusCode::SEE_OTHER);
    assert_eq!(login.headers()[header::LOCATION], "/");
    let cookie = login.headers()[header::SET_COOKIE].to_str().unwrap();
    assert_eq!(
        cookie,
        format!("skillseg-token-8080={TOKEN}; Path=/; HttpOnly; SameSite=Strict")
    );
    let (status, _) = send(
        &app,
        bare(
            "GET",
            "/api/sessions",
            &[HOST_HEADER, ("cookie", cookie.split(';').next().unwrap())],
            Body::empty(),
        ),
    )
    .await;
    assert_eq!(status, StatusCode::OK);

    // A wrong token gets the page, which says so, and no cookie.
    let wrong = app
        .clone()
        .oneshot(bare(
            "GET",
            "/?token=not-the-token-at-all",
            &[HOST_HEADER],
            Body::empty(),
        ))
        .await
        .unwrap();
    assert_eq!(wrong.status(), StatusCode::OK);
    assert!(!wrong.headers().contains_key(header::SET_COOKIE));
}

#[tokio::test]
async fn only_requests_for_this_server_by_name_are_answered() {
    let directory = scratch("access-host");
    let named = guard().allow_host("robot-pc.lab").unwrap();
    let app = router(hub(&directory), named);
    for (host, expected) in [
        ("127.0.0.1:8080", StatusCode::OK),
        ("localhost:8080", StatusCode::OK),
        ("robot-pc.lab:8080", StatusCode::OK),
        ("ROBOT-PC.lab", StatusCode::OK),
        // DNS rebinding: another name that now points here.
        ("evil.example:8080", StatusCode::FORBIDDEN),
        ("127.0.0.1.nip.io:8080", StatusCode::FORBIDDEN),
        ("10.1.2.3:8080", StatusCode::FORBIDDEN),
        ("user@127.0.0.1:8080", StatusCode::BAD_REQUEST),
    ] {
        for route in ["/api/sessions", "/"] {
            let (status, body) = send(
                &app,
                bare("GET", route, &[("host", host), BEARER], Body::empty()),
            )
            .await;
            assert_eq!(status, expected, "{route} as {host}: {body}");
            if status == StatusCode::FORBIDDEN {
                assert!(
                    body["error"].as_str().unwrap().contains("--allow-host"),
                    "{body}"
                );
            }
        }
    }
    let (status, _) = send(&app, bare("GET", "/api/sessions", &[BEARER], Body::empty())).await;
    assert_eq!(status, StatusCode::BAD_REQUEST, "no Host at all");
}

#[tokio::test]
async fn pages_of_other_origins_can_neither_change_nor_read_anything() {
    let directory = scratch("access-origin");
    let app = guarded(hub(&directory));
    let id = new_session(&app).await;
    let csv = csv_of(&held_out_stamping());
    let replay = format!("/api/sessions/{id}/replay?speed=1000");
    let cookie = ("cookie", "skillseg-token-8080=test-token-0123456789");
    // What a page elsewhere can send without asking first (a "simple" request), with the
    // cookie a same-site page gets: refused for its origin.
    for origin in [
        "http://evil.example",
        "http://127.0.0.1:9999",
        "http://localhost:8080",
        "null",
    ] {
        let headers = [
            HOST_HEADER,
            cookie,
            ("origin", origin),
            ("content-type", "text/plain"),
        ];
        let (status, body) = send(&app, bare("POST", &replay, &headers, csv.clone())).await;
        assert_eq!(status, StatusCode::FORBIDDEN, "{origin}: {body}");
        let edit = format!("/api/sessions/{id}/edit");
        let (status, _) = send(&app, bare("POST", &edit, &headers, r#"{"op":"undo"}"#)).await;
        assert_eq!(status, StatusCode::FORBIDDEN, "{origin}");
        let (status, _) = send(&app, bare("POST", "/api/sessions", &headers, "")).await;
        assert_eq!(status, StatusCode::FORBIDDEN, "{origin}");
        let view = format!("/api/sessions/{id}");
        let (status, _) = send(
            &app,
            bare(
                "GET",
                &view,
                &[HOST_HEADER, cookie, ("origin", origin)],
                Body::empty(),
            ),
        )
        .await;
        assert_eq!(status, StatusCode::FORBIDDEN, "{origin}");
    }
    let (_, view) = call(&app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
    assert_eq!(view["takes"], serde_json::json!([]), "nothing was recorded");
    // The page itself names its own origin: accepted.
    let own = [
        HOST_HEADER,
        cookie,
        ("origin", "http://127.0.0.1:8080"),
        ("content-type", "text/csv"),
    ];
    let (status, body) = send(&app, bare("POST", &replay, &own, csv)).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
    until_idle(&app, &id).await;
}

#[tokio::test]
async fn recordings_must_declare_their_media_type() {
    let directory = scratch("access-media");
    let app = guarded(hub(&directory));
    let id = new_session(&app).await;
    let csv = csv_of(&held_out_stamping());
    let replay = format!("/api/sessions/{id}/replay?speed=1000");
    let stream = format!("/api/sessions/{id}/stream");
    let lines = (0..10)
        .map(|i| wire_line(i as f64 * 0.02))
        .collect::<Vec<_>>()
        .join("\n");
    for (route, body, wrong) in [
        (&replay, csv.clone(), "text/plain"),
        (&replay, csv.clone(), "application/x-www-form-urlencoded"),
        (&replay, csv.clone(), "multipart/form-data; boundary=x"),
        (
            &stream,
            lines.clone().into_bytes(),
            "text/plain; charset=utf-8",
        ),
        (&stream, lines.clone().into_bytes(), "application/json"),
    ] {
        let headers = [HOST_HEADER, BEARER, ("content-type", wrong)];
        let (status, answer) = send(&app, bare("POST", route, &headers, body)).await;
        assert_eq!(
            status,
            StatusCode::UNSUPPORTED_MEDIA_TYPE,
            "{route} as {wrong}: {answer}"
        );
        assert!(
            answer["error"].as_str().unwrap().contains(wrong),
            "{answer}"
        );
    }
    let (status, _) = send(
        &app,
        bare("POST", &stream, &[HOST_HEADER, BEARER], lines.clone()),
    )
    .await;
    assert_eq!(status, StatusCode::UNSUPPORTED_MEDIA_TYPE, "no media type");
    let (_, view) = call(&app, "GET", &format!("/api/sessions/{id}"), Body::empty()).await;
    assert_eq!(view["takes"], serde_json::json!([]), "nothing was recorded");
    // Parameters and case do not matter.
    let headers = [
        HOST_HEADER,
        BEARER,
        ("content-type", "Text/CSV; charset=utf-8"),
    ];
    let (status, body) = send(&app, bare("POST", &replay, &headers, csv)).await;
    assert_eq!(status, StatusCode::ACCEPTED, "{body}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_driver_that_stops_sending_without_closing_ends_its_recording_with_what_it_sent() {
    let directory = scratch("access-idle");
    let idle = Duration::from_millis(300);
    let app = router(hub(&directory), guard().with_idle_timeout(idle));
    let id = new_session(&app).await;
    let (sender, receiver) = tokio::sync::mpsc::channel::<Result<String, std::io::Error>>(16);
    let body = Body::from_stream(tokio_stream::wrappers::ReceiverStream::new(receiver));
    let stream = request("POST", &format!("/api/sessions/{id}/stream"))
        .body(body)
        .unwrap();
    let answer = tokio::spawn({
        let app = app.clone();
        async move { send(&app, stream).await }
    });
    for i in 0..150 {
        sender
            .send(Ok(wire_line(i as f64 * 0.02) + "\n"))
            .await
            .unwrap();
    }
    // Half a line, then silence with the connection open.
    sender.send(Ok("{\"time\": 3.1".to_owned())).await.unwrap();
    let silent = Instant::now();
    let (status, report) = tokio::time::timeout(Duration::from_secs(10), answer)
        .await
        .expect("the silent stream was not ended")
        .unwrap();
    assert!(
        silent.elapsed() >= idle,
        "ended after {:?}",
        silent.elapsed()
    );
    assert_eq!(status, StatusCode::OK, "{report}");
    assert_eq!(report["samples"], 150);
    let error = report["errors"][0]["error"].as_str().unwrap();
    assert!(error.contains("nothing received for 0.3 s"), "{report}");
    let view = until_idle(&app, &id).await;
    assert_eq!(view["takes"][0]["accepted"], 150);
    assert_eq!(view["takes"][0]["finished"], true);
    assert!(!view["program"].as_array().unwrap().is_empty());
    drop(sender);
}

/// Sends one HTTP/1.1 request over `stream` and returns the whole answer as text.
async fn exchange(
    mut stream: impl tokio::io::AsyncRead + tokio::io::AsyncWrite + Unpin,
    request: &str,
) -> String {
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut answer = Vec::new();
    // A TLS peer may close without close_notify after `Connection: close`: keep what came.
    let _ = stream.read_to_end(&mut answer).await;
    String::from_utf8_lossy(&answer).into_owned()
}

fn server_config(directory: &std::path::Path, guard: Guard) -> ServerConfig {
    ServerConfig {
        guard,
        tls: None,
        sessions: directory.join("sessions"),
        model: base_model(),
        models: None,
        start: None,
        columns: Default::default(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn https_serves_with_the_given_certificate_and_a_secure_cookie() {
    let directory = scratch("access-tls");
    let certified =
        rcgen::generate_simple_self_signed(vec!["localhost".to_owned(), "127.0.0.1".to_owned()])
            .unwrap();
    let (cert, key) = (directory.join("cert.pem"), directory.join("key.pem"));
    std::fs::write(&cert, certified.cert.pem()).unwrap();
    std::fs::write(&key, certified.signing_key.serialize_pem()).unwrap();
    let token = Token::generate().unwrap();
    let guard = Guard::new("127.0.0.1:0".parse().unwrap(), Some(token.clone())).unwrap();
    let mut config = server_config(&directory, guard);
    config.tls = Some(skillseg_server::tls::load(&cert, &key).unwrap());
    let server = Server::bind(config).await.unwrap();
    let url = server.url().to_owned();
    let authority = url
        .strip_prefix("https://")
        .and_then(|rest| rest.split_once('/'))
        .expect("an https URL")
        .0
        .to_owned();
    assert!(
        url.ends_with(&format!("/?token={}", token.as_str())),
        "{url}"
    );
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let running = tokio::spawn(server.run(async {
        let _ = stopped.await;
    }));

    let mut roots = rustls::RootCertStore::empty();
    roots.add(certified.cert.der().clone()).unwrap();
    let provider = Arc::new(rustls::crypto::aws_lc_rs::default_provider());
    let client = rustls::ClientConfig::builder_with_provider(provider)
        .with_safe_default_protocol_versions()
        .unwrap()
        .with_root_certificates(roots)
        .with_no_client_auth();
    let connector = tokio_rustls::TlsConnector::from(Arc::new(client));
    let over_tls = |request: String| {
        let connector = connector.clone();
        let authority = authority.clone();
        async move {
            let tcp = tokio::net::TcpStream::connect(&authority).await.unwrap();
            let name = rustls::pki_types::ServerName::try_from("localhost").unwrap();
            exchange(connector.connect(name, tcp).await.unwrap(), &request).await
        }
    };
    let get = |route: &str, extra: &str| {
        format!("GET {route} HTTP/1.1\r\nHost: {authority}\r\n{extra}Connection: close\r\n\r\n")
    };
    let answer = over_tls(get(
        "/api/info",
        &format!("Authorization: Bearer {}\r\n", token.as_str()),
    ))
    .await;
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    assert!(answer.contains("\"skills\""), "{answer}");
    let answer = over_tls(get("/api/info", "")).await;
    assert!(answer.starts_with("HTTP/1.1 401"), "{answer}");
    let login = over_tls(get(&format!("/?token={}", token.as_str()), "")).await;
    assert!(login.starts_with("HTTP/1.1 303"), "{login}");
    assert!(login.contains("SameSite=Strict; Secure"), "{login}");
    // Plain HTTP on the TLS port gets no page.
    let tcp = tokio::net::TcpStream::connect(&authority).await.unwrap();
    let answer = exchange(tcp, &get("/", "")).await;
    assert!(!answer.contains("200 OK"), "{answer}");

    stop.send(()).unwrap();
    running.await.unwrap().unwrap();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_printed_url_logs_in_over_tcp_and_the_token_file_keeps_the_token() {
    let directory = scratch("access-url");
    let token_file = directory.join("private").join("token");
    std::fs::create_dir_all(token_file.parent().unwrap()).unwrap();
    let token = Token::from_file(&token_file).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&token_file).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600, "{mode:o}");
    }
    assert_eq!(Token::from_file(&token_file).unwrap(), token, "read back");
    std::fs::write(directory.join("short"), "abc\n").unwrap();
    let err = Token::from_file(&directory.join("short")).unwrap_err();
    assert!(err.contains("short") && err.contains("at least"), "{err}");

    let guard = Guard::new("127.0.0.1:0".parse().unwrap(), Some(token)).unwrap();
    let server = Server::bind(server_config(&directory, guard))
        .await
        .unwrap();
    let url = server.url().to_owned();
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let running = tokio::spawn(server.run(async {
        let _ = stopped.await;
    }));
    let (authority, path) = url
        .strip_prefix("http://")
        .and_then(|rest| rest.split_once('/'))
        .unwrap();
    let request = |route: &str, extra: &str| {
        format!("GET {route} HTTP/1.1\r\nHost: {authority}\r\n{extra}Connection: close\r\n\r\n")
    };
    let tcp = || tokio::net::TcpStream::connect(authority);
    let login = exchange(tcp().await.unwrap(), &request(&format!("/{path}"), "")).await;
    assert!(login.starts_with("HTTP/1.1 303"), "{login}");
    let cookie = login
        .lines()
        .find_map(|line| line.strip_prefix("set-cookie: "))
        .unwrap_or_else(|| panic!("no cookie: {login}"))
        .split(';')
        .next()
        .unwrap();
    let answer = exchange(
        tcp().await.unwrap(),
        &request("/api/sessions", &format!("Cookie: {cookie}\r\n")),
    )
    .await;
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    let answer = exchange(tcp().await.unwrap(), &request("/api/sessions", "")).await;
    assert!(answer.starts_with("HTTP/1.1 401"), "{answer}");
    stop.send(()).unwrap();
    running.await.unwrap().unwrap();
}
