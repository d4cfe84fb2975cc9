//! The receiver's alive counter check: first frame, repeat, jump, wrap-around, loss tolerance.

use protocol::{AliveCounter, AliveCounterCheck, CounterStatus, CounterWidth, DecodeError};

const OK: Result<CounterStatus, DecodeError> = Ok(CounterStatus::Ok { lost: 0 });

#[test]
fn first_frame_synchronises_on_any_value() {
    for v in 0..=14 {
        let mut c = AliveCounterCheck::new(CounterWidth::Alive4);
        assert_eq!(c.check(v), Ok(CounterStatus::First), "first {v}");
        assert_eq!(c.last(), Some(v));
    }
    let mut c = AliveCounterCheck::new(CounterWidth::Seq8);
    assert_eq!(c.check(200), Ok(CounterStatus::First));
    assert_eq!(c.check(201), OK);
}

#[test]
fn alive4_wraps_from_14_to_0() {
    let mut c = AliveCounterCheck::new(CounterWidth::Alive4);
    let mut value = AliveCounter::new(10).expect("in range");
    assert_eq!(c.check(value.get()), Ok(CounterStatus::First));
    let mut seen = Vec::new();
    for _ in 0..40 {
        value = value.next();
        seen.push(value.get());
        assert_eq!(c.check(value.get()), OK, "counter {}", value.get());
    }
    assert_eq!(&seen[..6], &[11, 12, 13, 14, 0, 1], "sequence {seen:?}");
    assert!(seen.iter().all(|&v| v <= 14), "15 never sent: {seen:?}");
}

#[test]
fn seq8_wraps_from_255_to_0() {
    let mut c = AliveCounterCheck::new(CounterWidth::Seq8);
    assert_eq!(c.check(254), Ok(CounterStatus::First));
    assert_eq!(c.check(255), OK);
    assert_eq!(c.check(0), OK);
    assert_eq!(c.check(1), OK);
}

#[test]
fn a_repeat_is_rejected_and_keeps_the_state() {
    let mut c = AliveCounterCheck::new(CounterWidth::Alive4);
    assert_eq!(c.check(3), Ok(CounterStatus::First));
    assert_eq!(c.check(3), Err(DecodeError::CounterRepeat { counter: 3 }));
    assert_eq!(c.check(3), Err(DecodeError::CounterRepeat { counter: 3 }));
    assert_eq!(c.check(4), OK, "next in sequence after repeats");
}

#[test]
fn a_jump_is_rejected_then_the_check_resynchronises() {
    let mut c = AliveCounterCheck::new(CounterWidth::Alive4);
    assert_eq!(c.check(13), Ok(CounterStatus::First));
    assert_eq!(
        c.check(1),
        Err(DecodeError::CounterJump {
            expected: 14,
            actual: 1
        })
    );
    assert_eq!(c.check(2), OK);
    let mut s = AliveCounterCheck::new(CounterWidth::Seq8);
    assert_eq!(s.check(255), Ok(CounterStatus::First));
    assert_eq!(
        s.check(2),
        Err(DecodeError::CounterJump {
            expected: 0,
            actual: 2
        })
    );
    // A counter that goes backwards is a (large) jump, not a repeat.
    assert_eq!(
        s.check(1),
        Err(DecodeError::CounterJump {
            expected: 3,
            actual: 1
        })
    );
}

#[test]
fn max_delta_tolerates_and_reports_lost_frames() {
    let mut c = AliveCounterCheck::with_max_delta(CounterWidth::Alive4, 3);
    assert_eq!(c.max_delta(), 3);
    assert_eq!(c.check(13), Ok(CounterStatus::First));
    assert_eq!(
        c.check(1),
        Ok(CounterStatus::Ok { lost: 2 }),
        "13 -> 1 skips 14 and 0"
    );
    assert_eq!(
        c.check(5),
        Err(DecodeError::CounterJump {
            expected: 2,
            actual: 5
        })
    );
    assert_eq!(
        AliveCounterCheck::with_max_delta(CounterWidth::Alive4, 0).max_delta(),
        1
    );
    assert_eq!(
        AliveCounterCheck::with_max_delta(CounterWidth::Alive4, 200).max_delta(),
        14
    );
    assert_eq!(
        AliveCounterCheck::with_max_delta(CounterWidth::Seq8, 255).max_delta(),
        255
    );
}

#[test]
fn values_outside_the_width_are_out_of_range() {
    let mut c = AliveCounterCheck::new(CounterWidth::Alive4);
    for v in [15u8, 16, 255] {
        assert_eq!(
            c.check(v),
            Err(DecodeError::OutOfRange {
                field: "alive",
                raw: u32::from(v)
            })
        );
    }
    assert_eq!(c.last(), None, "rejected values do not synchronise");
}

#[test]
fn reset_forgets_the_stream() {
    let mut c = AliveCounterCheck::new(CounterWidth::Seq8);
    assert_eq!(c.check(7), Ok(CounterStatus::First));
    c.reset();
    assert_eq!(
        c.check(7),
        Ok(CounterStatus::First),
        "after reset a repeat is a first frame"
    );
}

/// Every (last, next) pair and every max_delta against the rule written in SPEC.md.
#[test]
fn exhaustive_against_the_spec_rule() {
    for width in [CounterWidth::Alive4, CounterWidth::Seq8] {
        let m = width.modulus();
        let deltas: Vec<u8> = match width {
            CounterWidth::Alive4 => (1..=14).collect(),
            CounterWidth::Seq8 => vec![1, 2, 5, 128, 255],
        };
        for max_delta in deltas {
            for last in 0..m {
                for next in 0..m {
                    let mut c = AliveCounterCheck::with_max_delta(width, max_delta);
                    let last8 = u8::try_from(last).expect("< 256");
                    let next8 = u8::try_from(next).expect("< 256");
                    assert_eq!(c.check(last8), Ok(CounterStatus::First));
                    let delta = (next + m - last) % m;
                    let expected = if delta == 0 {
                        Err(DecodeError::CounterRepeat { counter: next8 })
                    } else if delta <= u16::from(max_delta) {
                        Ok(CounterStatus::Ok {
                            lost: u8::try_from(delta - 1).expect("small"),
                        })
                    } else {
                        Err(DecodeError::CounterJump {
                            expected: u8::try_from((last + 1) % m).expect("< 256"),
                            actual: next8,
                        })
                    };
                    let got = c.check(next8);
                    assert_eq!(
                        got, expected,
                        "{width:?} max_delta {max_delta}: {last} -> {next}"
                    );
                }
            }
        }
    }
}
