//! The checkpoint format's versions (unit tests of `checkpoint`).

use super::*;

fn sample() -> Checkpoint {
    let mut st = State::default();
    for k in 0..3 {
        st.push(Vec2::new(k as f32, 0.5), 0, 1000.0, [0.0; 4]);
        st.residual[k] = [1e-9, -2e-9, 3e-5, -4e-5];
    }
    Checkpoint {
        spec: "{}".into(),
        frames: "{}".into(),
        solver: SolverSnapshot {
            backend: "cpu".into(),
            state: st,
            time: 0.25,
            steps: 7,
            clock: vec![1, 2, 3],
            counters: vec![4, 5],
            carried: vec![],
        },
        cursor: LoopCursor {
            next_out: 0.5,
            next_frame: 0.5,
            k_frame: 1,
            last_row_step: 7,
            series_len: 2,
            wall_s: 1.5,
        },
    }
}

#[test]
fn residuals_round_trip_and_version_4_reads_them_as_zero() {
    let ck = sample();
    assert_eq!(Checkpoint::from_bytes(&ck.to_bytes()).unwrap(), ck);
    let old = Checkpoint::from_bytes(&ck.encode(4)).unwrap();
    assert_eq!(old.solver.state.residual, vec![[0.0; 4]; 3]);
    let mut want = ck.clone();
    want.solver.state.residual = vec![[0.0; 4]; 3];
    assert_eq!(old, want);
    // Older than 4: refused with its number.
    let mut v3 = ck.encode(4);
    v3[8..12].copy_from_slice(&3u32.to_le_bytes());
    let n = v3.len() - 4;
    let crc = crc32fast::hash(&v3[..n]);
    v3[n..].copy_from_slice(&crc.to_le_bytes());
    let e = Checkpoint::from_bytes(&v3).unwrap_err();
    assert!(e.contains("version 3") && e.contains("4 to 5"), "{e}");
}
