//! The emulated target: QEMU booting the firmware in a private folder, and the two named
//! pipes to it that carry `tst-link`'s checked frames both ways (host → target: with a
//! sequence number counted here; target → host: numbered by the target, read with a
//! [`CheckedReceiver`]: the pipe is lossless, so any frame it rejects fails the run).

use std::collections::VecDeque;
use std::fs::{File, OpenOptions};
use std::io::{BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use tst_link::{
    CheckedReceiver, HostMsg, Rejects, CHECKED_HEADER_BYTES, CRC_BYTES, MAX_CHECKED_PAYLOAD,
    MAX_FRAME_BYTES, SYNC,
};

use super::error::{io, PilError};
use super::options::{BadFrame, PilOptions};

/// Why the frame reader stopped.
enum ReadFault {
    /// end of file
    Closed,
    /// the target's stream held a frame the checked receiver refused
    Rejected(Rejects),
    /// the read failed
    Io(std::io::Error),
}

/// A running target and its link.
pub(super) struct Target {
    child: Child,
    to_target: File,
    from_target: Receiver<Result<Vec<u8>, ReadFault>>,
    dir: PathBuf,
    timeout: Duration,
    /// sequence number of the last frame sent
    seq: u16,
    /// the last good frames sent, newest last (only as many as a `Replay` injection needs)
    history: VecDeque<Vec<u8>>,
    history_len: usize,
}

/// The bytes of `bad`, to go in front of the good checked frame `good`; `history` holds
/// the good frames sent before, newest last.
fn bad_bytes(
    bad: &BadFrame,
    good: &[u8],
    history: &VecDeque<Vec<u8>>,
) -> Result<Vec<u8>, PilError> {
    let payload = good.len() - CHECKED_HEADER_BYTES - CRC_BYTES;
    match *bad {
        BadFrame::Garbage(ref bytes) => Ok(bytes.clone()),
        BadFrame::Truncated(n) if (CHECKED_HEADER_BYTES..good.len()).contains(&n) => {
            Ok(good[..n].to_vec())
        }
        BadFrame::Truncated(n) => Err(PilError::Injection(format!(
            "a frame of {} B cannot be truncated to {n} B",
            good.len()
        ))),
        BadFrame::Oversized(n) if n > MAX_CHECKED_PAYLOAD && n <= usize::from(u16::MAX) => {
            let mut f = vec![SYNC[0], SYNC[1], good[2], good[3]];
            f.extend_from_slice(&(n as u16).to_le_bytes());
            // a payload with no marker byte in it, so nothing inside starts a frame
            f.extend((0..n).map(|i| (i % 0x80) as u8));
            let crc = tst_link::crc16(&f[SYNC.len()..]);
            f.extend_from_slice(&crc.to_le_bytes());
            Ok(f)
        }
        BadFrame::Oversized(n) => Err(PilError::Injection(format!(
            "a payload of {n} B is not oversized (> {MAX_CHECKED_PAYLOAD} B) or does not fit the header"
        ))),
        BadFrame::Replay(n) if n >= 1 && n <= history.len() => {
            Ok(history[history.len() - n].clone())
        }
        BadFrame::Replay(n) => Err(PilError::Injection(format!(
            "no frame sent {n} frames before (history {})",
            history.len()
        ))),
        BadFrame::BitFlip(bit) => {
            let mut f = good.to_vec();
            let bit = bit % (8 * payload);
            f[CHECKED_HEADER_BYTES + bit / 8] ^= 1 << (bit % 8);
            Ok(f)
        }
    }
}

/// A fresh private folder for one target's pipes and logs.
fn private_dir() -> Result<PathBuf, PilError> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("tst-pil-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(io(format!("cannot create {}", dir.display())))?;
    Ok(dir)
}

fn mkfifo(path: &Path) -> Result<(), PilError> {
    // std has no mkfifo; the coreutils tool saves a libc dependency for two calls per run.
    let st = Command::new("mkfifo")
        .arg(path)
        .status()
        .map_err(io("cannot run mkfifo"))?;
    if st.success() {
        Ok(())
    } else {
        Err(PilError::Mkfifo(path.to_path_buf()))
    }
}

/// Read the target's checked stream from `r` and send each good new frame's payload on
/// `frames`, until the stream ends, fails or holds a frame the receiver refuses (then that
/// is sent as the last item). Stops when nobody listens any more.
fn read_frames(r: &mut impl Read, frames: &mpsc::Sender<Result<Vec<u8>, ReadFault>>) {
    let mut rx = Box::new(CheckedReceiver::new());
    loop {
        loop {
            let payload = rx.next_payload().map(<[u8]>::to_vec);
            // a refusal is seen by the time the good frame behind it is found: it goes
            // first
            if rx.rejects().total() > 0 {
                let _ = frames.send(Err(ReadFault::Rejected(rx.rejects())));
                return;
            }
            let Some(payload) = payload else { break };
            if frames.send(Ok(payload)).is_err() {
                return;
            }
        }
        match r.read(rx.space()) {
            Ok(0) => {
                let _ = frames.send(Err(ReadFault::Closed));
                return;
            }
            Ok(n) => rx.filled(n),
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => {
                let _ = frames.send(Err(ReadFault::Io(e)));
                return;
            }
        }
    }
}

/// What QEMU wrote to its stdout and stderr.
fn console(dir: &Path) -> String {
    let read = |n: &str| std::fs::read_to_string(dir.join(n)).unwrap_or_default();
    format!("{}{}", read("qemu.out"), read("qemu.err"))
}

/// QEMU while the link is being set up: killed and cleaned up on any failure.
struct Launching {
    child: Option<Child>,
    dir: PathBuf,
}

impl Launching {
    fn exited(&mut self) -> bool {
        self.child
            .as_mut()
            .is_some_and(|c| matches!(c.try_wait(), Ok(Some(_))))
    }

    fn fail(&mut self, what: &str) -> PilError {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
        PilError::Launch {
            what: what.to_string(),
            console: console(&self.dir),
        }
    }
}

impl Drop for Launching {
    fn drop(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

impl Target {
    /// Boot the firmware `elf` (a canonical path) under QEMU and open the link.
    pub(super) fn launch(elf: &Path, options: &PilOptions) -> Result<Target, PilError> {
        let dir = private_dir()?;
        let in_path = dir.join("tst_pil.in");
        let out_path = dir.join("tst_pil.out");
        mkfifo(&in_path)?;
        mkfifo(&out_path)?;
        let log =
            |name: &str| File::create(dir.join(name)).map_err(io(format!("cannot create {name}")));
        let child = Command::new(&options.qemu)
            .current_dir(&dir)
            .args(["-machine", "mps2-an386", "-cpu", "cortex-m4"])
            .args(["-display", "none", "-monitor", "none", "-serial", "null"])
            .args(["-semihosting-config", "enable=on,target=native"])
            .args(["-icount", "shift=0,sleep=off"])
            .arg("-kernel")
            .arg(elf)
            .stdin(Stdio::null())
            .stdout(log("qemu.out")?)
            .stderr(log("qemu.err")?)
            .spawn()
            .map_err(io(format!("cannot start {}", options.qemu.display())))?;
        let mut guard = Launching {
            child: Some(child),
            dir: dir.clone(),
        };

        // Open the pipes in the firmware's order (host → target first). An open blocks
        // until the other side opens too, so it runs in a thread we can give up on.
        let (tx_open, rx_open) = mpsc::channel();
        let (ip, op) = (in_path.clone(), out_path.clone());
        std::thread::spawn(move || {
            let r = (|| {
                let w = OpenOptions::new().write(true).open(&ip)?;
                let r = File::open(&op)?;
                Ok::<_, std::io::Error>((w, r))
            })();
            let _ = tx_open.send(r);
        });
        let deadline = Instant::now() + options.timeout;
        let (to_target, from_file) = loop {
            match rx_open.recv_timeout(Duration::from_millis(20)) {
                Ok(Ok(files)) => break files,
                Ok(Err(e)) => return Err(guard.fail(&format!("cannot open the PIL pipes: {e}"))),
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(guard.fail("the pipe opener died"))
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
            let exited = guard.exited();
            if exited || Instant::now() > deadline {
                // Opening a FIFO read-write never blocks and satisfies the opener
                // waiting on either end, so its thread finishes.
                let _a = OpenOptions::new().read(true).write(true).open(&in_path);
                let _b = OpenOptions::new().read(true).write(true).open(&out_path);
                let _ = rx_open.recv_timeout(options.timeout);
                let why = if exited {
                    "the target exited before opening the PIL link"
                } else {
                    "the target did not open the PIL link in time"
                };
                return Err(guard.fail(why));
            }
        };

        // Frames are read by a thread so that every wait has a timeout.
        let (tx_frames, from_target) = mpsc::channel();
        std::thread::spawn(move || {
            let mut r = BufReader::new(from_file);
            read_frames(&mut r, &tx_frames);
        });

        let Some(child) = guard.child.take() else {
            return Err(guard.fail("internal: QEMU handle lost"));
        };
        let history_len = options
            .inject
            .values()
            .flatten()
            .filter_map(|b| match b {
                BadFrame::Replay(n) => Some(*n),
                _ => None,
            })
            .max()
            .unwrap_or(0);
        Ok(Target {
            child,
            to_target,
            from_target,
            dir,
            timeout: options.timeout,
            seq: 0,
            history: VecDeque::with_capacity(history_len),
            history_len,
        })
    }

    /// Send one message and wait for the reply's payload.
    pub(super) fn exchange(&mut self, msg: &HostMsg) -> Result<Vec<u8>, PilError> {
        self.exchange_with(msg, &[])
    }

    /// Send the `bad` frames, then one message, all in one write (so the target finds
    /// them in one read); wait for the reply's payload.
    pub(super) fn exchange_with(
        &mut self,
        msg: &HostMsg,
        bad: &[BadFrame],
    ) -> Result<Vec<u8>, PilError> {
        let mut buf = [0u8; MAX_FRAME_BYTES];
        self.seq = self.seq.wrapping_add(1);
        let frame =
            tst_link::encode_checked_frame(msg, self.seq, &mut buf).map_err(PilError::Encode)?;
        let mut bytes = Vec::with_capacity(frame.len());
        for b in bad {
            bytes.extend(bad_bytes(b, frame, &self.history)?);
        }
        bytes.extend_from_slice(frame);
        if self.history_len > 0 {
            if self.history.len() == self.history_len {
                self.history.pop_front();
            }
            self.history.push_back(frame.to_vec());
        }
        if let Err(e) = self.to_target.write_all(&bytes) {
            return Err(self.link_error(format!("link write failed: {e}")));
        }
        match self.from_target.recv_timeout(self.timeout) {
            Ok(Ok(payload)) => Ok(payload),
            Ok(Err(ReadFault::Closed)) => Err(self.link_error("the target closed the link")),
            Ok(Err(ReadFault::Rejected(r))) => Err(self.link_error(format!(
                "the target sent a frame that fails its checks ({r:?})"
            ))),
            Ok(Err(ReadFault::Io(e))) => Err(self.link_error(format!("link read failed: {e}"))),
            Err(_) => Err(self.link_error("the target did not answer in time")),
        }
    }

    /// A link failure `what`, with what QEMU printed.
    pub(super) fn link_error(&self, what: impl Into<String>) -> PilError {
        PilError::Link {
            what: what.into(),
            console: console(&self.dir),
        }
    }

    /// What QEMU printed so far (the firmware's semihosting console).
    pub(super) fn console(&self) -> String {
        console(&self.dir)
    }

    /// Wait up to the timeout for QEMU to exit.
    pub(super) fn wait_exit(&mut self) -> Option<ExitStatus> {
        let deadline = Instant::now() + self.timeout;
        loop {
            match self.child.try_wait() {
                Ok(Some(s)) => return Some(s),
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(5))
                }
                _ => return None,
            }
        }
    }
}

impl Drop for Target {
    fn drop(&mut self) {
        if !matches!(self.child.try_wait(), Ok(Some(_))) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

#[cfg(test)]
mod tests {
    //! The bad frames the bridge injects are rejected for the reason they are meant for,
    //! by the receiver the firmware runs (here on the host, without QEMU).

    use super::*;
    use tst_controller::Inputs;
    use tst_link::{CheckedReceiver, Rejects};

    use crate::pil::options::RejectReason;

    fn good(seq: u16) -> Vec<u8> {
        let mut buf = [0u8; MAX_FRAME_BYTES];
        let msg = HostMsg::Tick(Inputs {
            t_us: u64::from(seq) * 100_000,
            ..Default::default()
        });
        tst_link::encode_checked_frame(&msg, seq, &mut buf)
            .unwrap()
            .to_vec()
    }

    fn count(r: &mut Rejects, reason: RejectReason) {
        *match reason {
            RejectReason::Garbage => &mut r.garbage,
            RejectReason::BadCrc => &mut r.bad_crc,
            RejectReason::Truncated => &mut r.truncated,
            RejectReason::Oversized => &mut r.oversized,
            RejectReason::Replayed => &mut r.replayed,
        } += 1;
    }

    #[test]
    fn each_bad_frame_is_rejected_for_its_reason_and_the_good_one_behind_it_received() {
        let history: VecDeque<Vec<u8>> = (1..=5).map(good).collect();
        let cases = [
            vec![BadFrame::Garbage(vec![1, 2, 3, 0x5A, 0xFF])],
            vec![BadFrame::Truncated(6)],
            vec![BadFrame::Truncated(100)],
            vec![BadFrame::Truncated(195)],
            vec![BadFrame::Oversized(MAX_CHECKED_PAYLOAD + 1)],
            vec![BadFrame::Oversized(65_535)],
            vec![BadFrame::Replay(1)],
            vec![BadFrame::Replay(5)],
            vec![BadFrame::BitFlip(0)],
            vec![BadFrame::BitFlip(1_000_003)],
            vec![
                BadFrame::Garbage(vec![9; 30]),
                BadFrame::Oversized(1100),
                BadFrame::BitFlip(77),
                BadFrame::Replay(2),
                BadFrame::Truncated(50),
            ],
        ];
        for bad in cases {
            let mut rx = CheckedReceiver::new();
            let mut stream = history.iter().flatten().copied().collect::<Vec<u8>>();
            let next = good(6);
            for b in &bad {
                stream.extend(bad_bytes(b, &next, &history).unwrap());
            }
            stream.extend(&next);
            let mut got = 0;
            let mut rest = &stream[..];
            while !rest.is_empty() {
                let space = rx.space();
                let n = space.len().min(rest.len());
                space[..n].copy_from_slice(&rest[..n]);
                rx.filled(n);
                rest = &rest[n..];
                while rx.poll::<HostMsg>().is_some() {
                    got += 1;
                }
            }
            let mut want = Rejects::default();
            bad.iter().for_each(|b| count(&mut want, b.reason()));
            assert_eq!(rx.rejects(), want, "{bad:?}");
            assert_eq!(got, 6, "{bad:?}: good frames received");
        }
    }

    #[test]
    fn impossible_bad_frames_are_errors() {
        let history: VecDeque<Vec<u8>> = [good(1)].into();
        let next = good(2);
        for bad in [
            BadFrame::Truncated(5),
            BadFrame::Truncated(next.len()),
            BadFrame::Oversized(MAX_CHECKED_PAYLOAD),
            BadFrame::Oversized(65_536),
            BadFrame::Replay(0),
            BadFrame::Replay(2),
        ] {
            assert!(bad_bytes(&bad, &next, &history).is_err(), "{bad:?}");
        }
    }
}

#[cfg(test)]
mod stream_tests {
    use super::*;

    fn frame(seq: u16, payload: &[u8]) -> Vec<u8> {
        let mut buf = [0u8; 64];
        match tst_link::encode_checked_frame(payload, seq, &mut buf) {
            Ok(f) => f.to_vec(),
            Err(e) => panic!("{e}"),
        }
    }

    /// The target's stream is read with the checked receiver: good frames come out in
    /// order, in whatever pieces the pipe hands them; the first frame that fails its
    /// checks (the pipe is lossless: the target sent it wrong) ends the stream as an error.
    #[test]
    fn the_target_stream_hands_out_good_frames_and_fails_on_a_corrupt_one() {
        let mut stream = frame(1, b"one");
        stream.extend(frame(2, b"two"));
        let mut bad = frame(3, b"three");
        bad[8] ^= 0x10;
        stream.extend(bad);
        stream.extend(frame(4, b"four"));
        let (tx, rx) = mpsc::channel();
        // a reader that hands out three bytes at a time
        struct Trickle(VecDeque<u8>);
        impl Read for Trickle {
            fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
                let n = buf.len().min(3).min(self.0.len());
                for b in buf.iter_mut().take(n) {
                    *b = self.0.pop_front().unwrap_or(0);
                }
                Ok(n)
            }
        }
        read_frames(&mut Trickle(stream.into()), &tx);
        drop(tx);
        let got: Vec<_> = rx.iter().collect();
        assert_eq!(got.len(), 3, "two good frames, then the refusal");
        assert!(matches!(&got[0], Ok(p) if p.ends_with(b"one")));
        assert!(matches!(&got[1], Ok(p) if p.ends_with(b"two")));
        assert!(
            matches!(&got[2], Err(ReadFault::Rejected(r)) if r.bad_crc == 1),
            "the corrupt frame must end the stream as a bad CRC"
        );
    }

    #[test]
    fn a_target_stream_that_ends_is_closed() {
        let (tx, rx) = mpsc::channel();
        read_frames(&mut &frame(1, b"only")[..], &tx);
        drop(tx);
        let got: Vec<_> = rx.iter().collect();
        assert!(matches!(&got[..], [Ok(_), Err(ReadFault::Closed)]));
    }
}
