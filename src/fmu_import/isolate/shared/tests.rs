//! The shared channel on its own: two mappings of one area (as Spindle and its host
//! have), a peer that is a thread or a short-lived process.

use super::*;
use std::process::Command;

/// The area as Spindle creates it and as the host maps it from its descriptor.
fn both_sides() -> (Shared, Shared) {
    let (parent, fd) = Shared::create().expect("memfd");
    let host = Shared::open(fd).expect("the host maps it");
    (parent, host)
}

fn always() -> bool {
    true
}

#[test]
fn a_request_and_its_reply_round_trip_between_two_mappings() {
    let (parent, host) = both_sides();
    let seen = parent.to_parent().value();
    let peer = std::thread::spawn(move || {
        let number = host
            .to_host()
            .wait(0, None, Duration::from_millis(5), &mut always)
            .unwrap();
        let mut request = Vec::new();
        assert_eq!(host.take_request(&mut request), Ok(Place::Here));
        // Past the spin, so that the parent's wait sleeps on the futex and is woken.
        std::thread::sleep(Duration::from_millis(20));
        request.reverse();
        host.publish_reply(number, Some(&request));
    });
    let number = parent.publish_request(Some(b"abc\x00\xff"));
    assert_eq!(number, 1);
    let start = Instant::now();
    let deadline = Some(start + Duration::from_secs(10));
    parent
        .to_parent()
        .wait(seen, deadline, Duration::from_millis(5), &mut always)
        .unwrap();
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "the wake-up came late"
    );
    assert_eq!(parent.replied_to(), number);
    let mut reply = Vec::new();
    assert_eq!(parent.take_reply(&mut reply), Ok(Place::Here));
    assert_eq!(reply, b"\xff\x00cba");
    peer.join().unwrap();
}

#[test]
fn a_message_larger_than_the_area_is_sent_over_the_socket() {
    let (parent, host) = both_sides();
    parent.publish_request(Some(&vec![7u8; CAPACITY + 1]));
    let mut out = Vec::new();
    assert_eq!(host.take_request(&mut out), Ok(Place::Socket));
    parent.publish_request(Some(&vec![7u8; CAPACITY]));
    assert_eq!(host.take_request(&mut out), Ok(Place::Here));
    assert_eq!(out.len(), CAPACITY);
}

#[test]
fn a_garbage_length_in_the_shared_area_is_an_error() {
    let (parent, host) = both_sides();
    // What a broken host may leave: a length beyond the area (not the socket's mark).
    for garbage in [CAPACITY as u32 + 1, u32::MAX - 1] {
        host.word(REPLY_LEN).store(garbage, SeqCst);
        let mut out = vec![1, 2, 3];
        let e = parent.take_reply(&mut out).unwrap_err();
        assert!(e.contains(&format!("{garbage} bytes")), "{e}");
    }
}

#[test]
fn a_peer_that_dies_while_awaited_is_noticed_within_the_time_limit() {
    let (parent, _host) = both_sides();
    let mut peer = Command::new("sleep").arg("0.2").spawn().expect("sleep");
    let mut alive = || matches!(peer.try_wait(), Ok(None));
    let start = Instant::now();
    let deadline = Some(start + Duration::from_secs(30));
    let seen = parent.to_parent().value();
    let waited = parent
        .to_parent()
        .wait(seen, deadline, Duration::from_millis(5), &mut alive);
    let took = start.elapsed();
    assert_eq!(waited, Err(Waited::PeerGone));
    assert!(
        took >= Duration::from_millis(150) && took < Duration::from_secs(5),
        "noticed after {took:?}, not soon after the peer's 0.2 s"
    );
}

#[test]
fn a_wait_past_its_deadline_times_out() {
    let (parent, _host) = both_sides();
    let start = Instant::now();
    let deadline = Some(start + Duration::from_millis(80));
    let waited = parent
        .to_parent()
        .wait(0, deadline, Duration::from_millis(30), &mut always);
    let took = start.elapsed();
    assert_eq!(waited, Err(Waited::TimedOut));
    assert!(
        took >= Duration::from_millis(80) && took < Duration::from_secs(5),
        "{took:?}"
    );
}

#[test]
fn a_descriptor_that_is_not_the_sealed_area_is_refused() {
    let file = std::fs::File::open("/proc/self/exe").unwrap();
    let e = Shared::open(OwnedFd::from(file)).err().expect("refused");
    assert!(e.to_string().contains("not the sealed area"), "{e}");
}
