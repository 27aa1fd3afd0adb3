//! [`PilBridge`]: the flight computer that runs on the emulated target.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;
use std::rc::Rc;
use std::time::Instant;

use tst_controller::{Config, Controller, Inputs, Outputs, Telecommand, WriteReport};
use tst_link::{HostMsg, Report, TargetMsg, MAX_FRAME_BYTES};

use crate::devices::Devices;
use crate::flight::{ctl_devices, FlightComputer, SimCtlDevices, TickError};

use super::error::{io, PilError};
use super::options::{BadFrame, PilOptions};
use super::stats::{PilStats, PilStatsHandle, ShadowComparison};
use super::target::Target;

/// The flight computer that runs on the emulated target: each tick it reads the simulated
/// devices exactly as the controller's own `Runner::tick` does, ships the [`Inputs`] to
/// the target, receives its [`Outputs`], and writes the commands.
pub struct PilBridge {
    devices: SimCtlDevices,
    last: Inputs,
    /// what became of the last tick's command writes (the next inputs carry it, as the
    /// runner's do)
    last_write: WriteReport,
    target: Target,
    shadow: Option<Controller>,
    stats: PilStatsHandle,
    started: Instant,
    finished: bool,
    /// control ticks exchanged so far
    ticks: u64,
    /// bad frames still to send, by tick (`PilOptions::inject`)
    inject: BTreeMap<u64, Vec<BadFrame>>,
    /// the telecommand the next tick carries
    command: Option<Telecommand>,
}

impl PilBridge {
    /// Boot `elf` under QEMU, send it `config`, and wait for it to build its controller.
    ///
    /// The returned handle stays valid after the bridge is boxed and consumed by a
    /// simulation; the target's final report lands in it when the bridge is dropped (or
    /// [`PilBridge::finish`]ed).
    pub fn launch(
        elf: &Path,
        config: &Config,
        devices: &Devices,
        options: &PilOptions,
    ) -> Result<(PilBridge, PilStatsHandle), PilError> {
        let started = Instant::now();
        let elf = elf
            .canonicalize()
            .map_err(io(format!("firmware {}", elf.display())))?;
        let shadow = if options.shadow {
            let c = Controller::new(*config).map_err(|e| PilError::Shadow {
                field: e.field,
                reason: e.reason,
            })?;
            Some(c)
        } else {
            None
        };
        let target = Target::launch(&elf, options)?;
        let stats = Rc::new(RefCell::new(PilStats::default()));
        let mut bridge = PilBridge {
            devices: ctl_devices(devices),
            last: Inputs::default(),
            last_write: WriteReport {
                held_known: true,
                ..WriteReport::default()
            },
            target,
            shadow,
            stats: stats.clone(),
            started,
            finished: false,
            ticks: 0,
            inject: options.inject.clone(),
            command: None,
        };
        let payload = bridge.target.exchange(&HostMsg::Config(*config))?;
        match bridge.reply(&payload)? {
            TargetMsg::Ready(r) => stats.borrow_mut().ready = Some(r),
            TargetMsg::Rejected(field, reason) => {
                return Err(PilError::Rejected {
                    field: field.to_string(),
                    reason: reason.to_string(),
                })
            }
            other => return Err(unexpected("Config", &other)),
        }
        if options.shadow {
            stats.borrow_mut().shadow = Some(ShadowComparison::default());
        }
        Ok((bridge, stats))
    }

    /// The target's reply in `payload`; its `Error` message is an error here.
    fn reply<'a>(&self, payload: &'a [u8]) -> Result<TargetMsg<'a>, PilError> {
        match tst_link::decode::<TargetMsg<'_>>(payload) {
            Ok(TargetMsg::Error(e)) => Err(self.target.link_error(format!("target: {e}"))),
            Ok(m) => Ok(m),
            Err(e) => Err(self
                .target
                .link_error(format!("undecodable frame from the target: {e}"))),
        }
    }

    /// The shared statistics handle.
    pub fn stats(&self) -> PilStatsHandle {
        self.stats.clone()
    }

    /// End the session: the target reports its measurements and exits.
    pub fn finish(&mut self) -> Result<Report, PilError> {
        if self.finished {
            return self.stats.borrow().report.ok_or(PilError::NoReport);
        }
        self.finished = true;
        let payload = self.target.exchange(&HostMsg::Finish);
        let status = self.target.wait_exit();
        let mut st = self.stats.borrow_mut();
        st.wall_s = self.started.elapsed().as_secs_f64();
        st.console = self.target.console();
        let payload = payload?;
        let report = match self.reply(&payload)? {
            TargetMsg::Report(r) => r,
            other => return Err(unexpected("Finish", &other)),
        };
        st.report = Some(report);
        match status {
            Some(s) if s.success() => Ok(report),
            Some(s) => Err(PilError::Exit(s)),
            None => Err(PilError::Hung),
        }
    }

    fn read_inputs(&mut self) -> Inputs {
        // the controller runner's own reads: same order, same error handling, and the
        // report of the last writes
        let mut inp = self.devices.read_inputs(&self.last);
        inp.last_write = self.last_write;
        self.last = inp;
        inp
    }

    fn write_commands(&mut self, out: &Outputs) -> bool {
        self.last_write = self.devices.write(out, &self.last_write);
        !self.last_write.errors.any()
    }

    fn compare(&mut self, inputs: &Inputs, target: &Outputs) {
        let Some(host) = self.shadow.as_mut().map(|c| c.step(inputs)) else {
            return;
        };
        let mut st = self.stats.borrow_mut();
        let Some(cmp) = st.shadow.as_mut() else {
            return;
        };
        // Bit-for-bit through the wire format: NaN fields compare equal to themselves.
        let (mut a, mut b) = ([0u8; MAX_FRAME_BYTES], [0u8; MAX_FRAME_BYTES]);
        let same = tst_link::encode(target, &mut a).ok() == tst_link::encode(&host, &mut b).ok();
        if same {
            cmp.identical_ticks += 1;
        } else if cmp.first_difference_tick.is_none() {
            cmp.first_difference_tick = Some(cmp.ticks);
        }
        if target.mode != host.mode {
            cmp.mode_mismatches += 1;
        }
        let d = |a: f32, b: f32| f64::from((a - b).abs());
        cmp.max_reel_rate_diff_m_s = cmp
            .max_reel_rate_diff_m_s
            .max(d(target.reel_rate_cmd_m_s, host.reel_rate_cmd_m_s));
        cmp.max_offset_diff_m = cmp
            .max_offset_diff_m
            .max(d(target.offset_cmd_u_m, host.offset_cmd_u_m))
            .max(d(target.offset_cmd_v_m, host.offset_cmd_v_m));
        cmp.ticks += 1;
    }
}

/// A reply of the wrong kind to the message `to`.
fn unexpected(to: &'static str, reply: &TargetMsg<'_>) -> PilError {
    PilError::Unexpected {
        to,
        reply: format!("{reply:?}"),
    }
}

impl FlightComputer for PilBridge {
    fn tick(&mut self) -> Result<Outputs, TickError> {
        let mut inputs = self.read_inputs();
        // the telecommand rides to the target in the tick's inputs
        inputs.command = self.command.take();
        let bad = self.inject.remove(&self.ticks).unwrap_or_default();
        let payload = self.target.exchange_with(&HostMsg::Tick(inputs), &bad)?;
        let reply = match self.reply(&payload)? {
            TargetMsg::Tick(t) => t,
            other => return Err(unexpected("Tick", &other).into()),
        };
        let out = reply.outputs;
        self.compare(&inputs, &out);
        let written = self.write_commands(&out);
        let mut st = self.stats.borrow_mut();
        st.step_systicks.push(reply.step_systicks);
        if reply.rejects != st.rejects {
            st.rejects = reply.rejects;
            st.reject_log.push((self.ticks, reply.rejects));
        }
        self.ticks += 1;
        if !written {
            st.write_error_count = st.write_error_count.saturating_add(1);
        }
        Ok(out)
    }

    fn command(&mut self, command: Telecommand) {
        self.command = Some(command);
    }
}

impl Drop for PilBridge {
    fn drop(&mut self) {
        if !self.finished {
            let _ = self.finish();
        }
        // the target (QEMU and its folder) goes with the bridge
    }
}
