//! A finished lockstep run as bytes, so that the shards of a sharded
//! experiment can hand their runs to the merge: the facts of its record and
//! its trajectory, every `f64` as its exact little-endian bits (NaN
//! included), or the message of the error that ended it. Not a wire
//! format: written and read by the same build.

use crate::run::{Counts, RunFacts, Sample, MAX_COORDS};

const MAGIC: &[u8; 16] = b"legservo-run v1\n";

/// A stored run: its facts and trajectory, or why it could not run.
pub type StoredRun = Result<(RunFacts, Vec<Sample>), String>;

pub fn encode(run: &StoredRun) -> Vec<u8> {
    let mut w = Writer(MAGIC.to_vec());
    match run {
        Err(message) => {
            w.u8(0);
            w.str(message);
        }
        Ok((facts, trajectory)) => {
            w.u8(1);
            w.str(&facts.mode);
            w.str(&facts.law);
            for v in [facts.counts.ticks, facts.counts.saturated, facts.counts.invalid] {
                w.u64(v);
            }
            w.f64(facts.feature_error_final);
            match &facts.stop_reason {
                None => w.u8(0),
                Some(r) => {
                    w.u8(1);
                    w.str(r);
                }
            }
            w.u64(trajectory.len() as u64);
            for s in trajectory {
                w.f64(s.t_s);
                for a in [&s.q, &s.qdot_cmd, &s.pose] {
                    a.iter().for_each(|v| w.f64(*v));
                }
                match &s.estimate {
                    None => w.u8(0),
                    Some(e) => {
                        w.u8(1);
                        e.iter().for_each(|v| w.f64(*v));
                    }
                }
                for v in [s.error_m, s.orientation_error_rad, s.feature_error] {
                    w.f64(v);
                }
                w.u8(u8::from(s.saturated) | (u8::from(s.valid) << 1));
            }
        }
    }
    w.0
}

/// Reads [`encode`]'s bytes; `Err` says what is wrong with them.
pub fn decode(bytes: &[u8]) -> Result<StoredRun, String> {
    let mut r = Reader { bytes, at: 0 };
    if r.take(MAGIC.len())? != MAGIC {
        return Err("not a stored run (bad header)".into());
    }
    let run = match r.u8()? {
        0 => Err(r.str()?),
        1 => {
            let (mode, law) = (r.str()?, r.str()?);
            let counts = Counts { ticks: r.u64()?, saturated: r.u64()?, invalid: r.u64()? };
            let feature_error_final = r.f64()?;
            let stop_reason = match r.u8()? {
                0 => None,
                1 => Some(r.str()?),
                k => return Err(format!("bad stop-reason tag {k}")),
            };
            let n = r.u64()? as usize;
            let per_sample = 8 * (1 + 3 * MAX_COORDS + 3) + 2;
            if n > r.left() / per_sample {
                return Err(format!("cut off: {n} samples do not fit in {} bytes", r.left()));
            }
            let mut trajectory = Vec::with_capacity(n);
            for _ in 0..n {
                let t_s = r.f64()?;
                let (q, qdot_cmd, pose) = (r.coords()?, r.coords()?, r.coords()?);
                let estimate = match r.u8()? {
                    0 => None,
                    1 => Some(r.coords()?),
                    k => return Err(format!("bad estimate tag {k}")),
                };
                let (error_m, orientation_error_rad, feature_error) = (r.f64()?, r.f64()?, r.f64()?);
                let flags = r.u8()?;
                trajectory.push(Sample {
                    t_s,
                    q,
                    qdot_cmd,
                    pose,
                    estimate,
                    error_m,
                    orientation_error_rad,
                    feature_error,
                    saturated: flags & 1 != 0,
                    valid: flags & 2 != 0,
                });
            }
            Ok((RunFacts { mode, law, counts, feature_error_final, stop_reason }, trajectory))
        }
        k => return Err(format!("bad run tag {k}")),
    };
    if r.left() != 0 {
        return Err(format!("{} bytes after the run", r.left()));
    }
    Ok(run)
}

struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn left(&self) -> usize {
        self.bytes.len() - self.at
    }
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        if n > self.left() {
            return Err(format!("cut off at byte {}", self.bytes.len()));
        }
        self.at += n;
        Ok(&self.bytes[self.at - n..self.at])
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn u64(&mut self) -> Result<u64, String> {
        let b = self.take(8)?;
        Ok(u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn coords(&mut self) -> Result<[f64; MAX_COORDS], String> {
        let mut a = [0.0; MAX_COORDS];
        for v in &mut a {
            *v = self.f64()?;
        }
        Ok(a)
    }
    fn str(&mut self) -> Result<String, String> {
        let n = self.u64()? as usize;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| "a string that is not UTF-8".to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(k: usize) -> Sample {
        let c = |x: f64| std::array::from_fn(|i| x + i as f64 * 0.1);
        Sample {
            t_s: k as f64 * 1e-3,
            q: c(0.3),
            qdot_cmd: c(-1.0),
            pose: c(0.01),
            estimate: k.is_multiple_of(2).then(|| c(0.02)),
            error_m: 1e-7,
            orientation_error_rad: f64::NAN,
            feature_error: 0.25,
            saturated: k == 1,
            valid: k != 2,
        }
    }

    #[test]
    fn runs_come_back_bit_for_bit_and_bad_bytes_are_named() {
        let facts = RunFacts {
            mode: "lockstep".into(),
            law: "line-joint".into(),
            counts: Counts { ticks: 3, saturated: 1, invalid: 1 },
            feature_error_final: f64::NAN,
            stop_reason: Some("singular".into()),
        };
        let run: StoredRun = Ok((facts, (0..4).map(sample).collect()));
        let bytes = encode(&run);
        let (f, t) = decode(&bytes).unwrap().unwrap();
        let (f0, t0) = run.as_ref().unwrap();
        assert_eq!(
            (f.mode.as_str(), f.law.as_str(), f.counts, &f.stop_reason),
            (f0.mode.as_str(), "line-joint", f0.counts, &f0.stop_reason)
        );
        assert!(f.feature_error_final.is_nan());
        assert_eq!(t.len(), 4);
        for (a, b) in t.iter().zip(t0) {
            assert_eq!((a.t_s, a.q, a.estimate, a.saturated, a.valid), (b.t_s, b.q, b.estimate, b.saturated, b.valid));
            assert_eq!(a.orientation_error_rad.to_bits(), b.orientation_error_rad.to_bits());
        }
        assert_eq!(decode(&encode(&Err("no".into()))).unwrap(), Err("no".into()));
        assert!(decode(&bytes[..bytes.len() - 3]).unwrap_err().contains("cut off"));
        assert!(decode(b"something else entirely").unwrap_err().contains("header"));
        let mut long = bytes.clone();
        long.push(0);
        assert!(decode(&long).unwrap_err().contains("after the run"));
    }
}
