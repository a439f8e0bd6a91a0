//! The safe layer against the real libhelics.so (`pip install helics`): a broker and two
//! federates in this process exchange bytes at granted times; a federate whose peer never
//! requests time gets a timeout error, not a hang.

use super::*;
use crate::ports::{ports_for, PortBlock};

fn helics() -> Helics {
    Helics::load().expect("libhelics.so (pip install helics into the venv of $IES_PYTHON)")
}

fn config(port: u16, timeout_ms: u64) -> FederateConfig {
    FederateConfig {
        core_type: "zmq".into(),
        core_init: format!(
            "--broker_address=tcp://127.0.0.1 --brokerport={port} --localinterface=127.0.0.1 --loglevel=error"
        ),
        timeout: Duration::from_millis(timeout_ms),
        join_timeout: Duration::from_secs(30),
    }
}

#[test]
fn the_library_reports_a_3x_version() {
    let v = helics().version();
    assert!(v.starts_with('3'), "HELICS version {v:?}");
}

#[test]
fn two_federates_exchange_bytes_at_granted_times() {
    let h = helics();
    let ports = PortBlock::reserve(ports_for(2)).unwrap();
    let port = ports.broker_port();
    let broker = h
        .broker("zmq", "test_exchange", &ports.broker_options(2))
        .unwrap();
    assert!(broker.is_connected());
    let h2 = h.clone();
    let echo = std::thread::spawn(move || -> Result<Vec<Vec<u8>>, HelicsError> {
        let mut f = h2.federate("echo", &config(port, 20_000))?;
        let input = f.subscribe("test/ping")?;
        let out = f.publish("test/pong")?;
        f.enter_executing()?;
        let mut got = Vec::new();
        for k in 1..=3 {
            f.request_time(f64::from(k) + 0.5)?;
            if let Some(b) = f.receive(input)? {
                let mut reply = b.clone();
                reply.reverse();
                f.send(out, &reply)?;
                got.push(b);
            }
        }
        f.finalize()?;
        Ok(got)
    });
    let mut f = h.federate("ping", &config(port, 20_000)).unwrap();
    let out = f.publish("test/ping").unwrap();
    let input = f.subscribe("test/pong").unwrap();
    f.enter_executing().unwrap();
    let mut replies = Vec::new();
    for k in 1..=3 {
        f.request_time(f64::from(k)).unwrap();
        // Bytes of any value, NUL and 0xff included.
        let msg = vec![k as u8, 0, 0xff, 42];
        f.send(out, &msg).unwrap();
        f.request_time(f64::from(k) + 0.75).unwrap();
        replies.push(f.receive(input).unwrap().expect("the reply in its slot"));
        // Read once: no update until the next reply.
        assert_eq!(f.receive(input).unwrap(), None);
    }
    f.finalize().unwrap();
    let got = echo.join().unwrap().unwrap();
    assert_eq!(got.len(), 3);
    for (k, (g, r)) in got.iter().zip(&replies).enumerate() {
        assert_eq!(g, &vec![k as u8 + 1, 0, 0xff, 42]);
        let mut back = r.clone();
        back.reverse();
        assert_eq!(&back, g);
    }
    assert!(broker.wait_for_disconnect(Duration::from_secs(10)).unwrap());
}

#[test]
fn a_silent_peer_is_a_timeout_error() {
    let h = helics();
    let ports = PortBlock::reserve(ports_for(2)).unwrap();
    let port = ports.broker_port();
    let _broker = h
        .broker("zmq", "test_timeout", &ports.broker_options(2))
        .unwrap();
    let h2 = h.clone();
    let (tx, rx) = std::sync::mpsc::channel::<()>();
    // A peer that joins, then never asks for time until told to leave.
    let silent = std::thread::spawn(move || {
        let mut f = h2.federate("silent", &config(port, 20_000)).unwrap();
        let _ = f.subscribe("test/out").unwrap();
        let _ = f.publish("test/silent").unwrap();
        f.enter_executing().unwrap();
        let _ = rx.recv();
        f.global_error("test over");
    });
    let mut f = h.federate("waiter", &config(port, 500)).unwrap();
    let _ = f.publish("test/out").unwrap();
    let _ = f.subscribe("test/silent").unwrap();
    f.enter_executing().unwrap();
    // The first request may be granted (the peer is at 0 and may publish at 0 only); a later
    // one needs the peer to move.
    let start = Instant::now();
    let err = (1..=3)
        .find_map(|k| f.request_time(f64::from(k)).err())
        .expect("a timeout");
    assert!(matches!(err, HelicsError::Timeout { .. }), "{err}");
    assert!(start.elapsed() < Duration::from_secs(5));
    assert!(err.to_string().contains("did not complete within"));
    tx.send(()).unwrap();
    silent.join().unwrap();
}

#[test]
fn two_federations_in_one_process_do_not_mix() {
    // Each broker waits for one federate. Were the second federate to join the first one's
    // core (HELICS's default without a core name), the first broker would see two federates
    // and the second none, and the second federate could not enter executing mode.
    let h = helics();
    let blocks = [
        PortBlock::reserve(ports_for(1)).unwrap(),
        PortBlock::reserve(ports_for(1)).unwrap(),
    ];
    let ports = [blocks[0].broker_port(), blocks[1].broker_port()];
    let brokers: Vec<_> = blocks
        .iter()
        .enumerate()
        .map(|(i, b)| {
            h.broker("zmq", &format!("test_apart_{i}"), &b.broker_options(1))
                .unwrap()
        })
        .collect();
    let config_short = |port| {
        let mut c = config(port, 5_000);
        c.join_timeout = Duration::from_secs(10);
        c
    };
    let mut a = h.federate("apart_a", &config_short(ports[0])).unwrap();
    let mut b = h.federate("apart_b", &config_short(ports[1])).unwrap();
    let _ = a.publish("apart/a").unwrap();
    let _ = b.publish("apart/b").unwrap();
    a.enter_executing().unwrap();
    b.enter_executing().unwrap();
    a.request_time(1.0).unwrap();
    b.request_time(2.0).unwrap();
    a.finalize().unwrap();
    b.finalize().unwrap();
    for broker in &brokers {
        assert!(broker.wait_for_disconnect(Duration::from_secs(10)).unwrap());
    }
}
