//! Plain data of the bottom layer: what the controller reads in a tick ([`Inputs`], with
//! the device errors and the previous tick's writes), and the [`Mode`] and [`FaultFlags`]
//! the supervisor decides and every later stage reads. Imports nothing of the crate; the
//! record of a tick ([`Outputs`](crate::Outputs), [`Telemetry`](crate::Telemetry)) is in
//! `telemetry.rs`, which embeds the stages' outputs.

use serde::{Deserialize, Serialize};
use tst_hal::{
    ErrorKind, OffsetReading, RelativePoseSample, TensionSample, TetherDirectionSample,
    TugAttitudeSample, WinchReading,
};

/// Which device reads failed this tick, and how (the driver's [`ErrorKind`]).
///
/// Where a device has an error the matching sample in [`Inputs`] holds the previous sample.
/// Serialised as one `u32`, four bits per device in field order from the lowest: 0 for
/// no error, `1 + ErrorKind::code` for an error (one word on the PIL link and in the
/// telemetry record, instead of seven tagged enums). Deserialising refuses a word with an
/// unknown kind or a bit above the seventh device: the link has one form per message.
///
/// ```
/// use tst_controller::ReadErrors;
/// use tst_hal::ErrorKind;
/// let e = ReadErrors { tension: Some(ErrorKind::Timeout), ..ReadErrors::default() };
/// assert_eq!(e.packed(), 2 << 12);
/// assert_eq!(ReadErrors::unpacked(e.packed()), e);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadErrors {
    /// [-] the clock read failed
    pub clock: Option<ErrorKind>,
    /// [-] the tug attitude read failed
    pub tug: Option<ErrorKind>,
    /// [-] the relative-pose read failed
    pub pose: Option<ErrorKind>,
    /// [-] the tension read failed
    pub tension: Option<ErrorKind>,
    /// [-] the tether direction read failed
    pub direction: Option<ErrorKind>,
    /// [-] the winch read failed
    pub winch: Option<ErrorKind>,
    /// [-] the offset stage read failed
    pub offset: Option<ErrorKind>,
}

impl ReadErrors {
    /// [-] the errors packed into one word (see the type's documentation).
    pub fn packed(&self) -> u32 {
        self.devices().iter().rev().fold(0, |acc, e| {
            acc << 4 | e.map_or(0, |k| 1 + u32::from(k.code()))
        })
    }

    /// The errors of a [`ReadErrors::packed`] word (a nibble beyond the kinds known here
    /// reads as [`ErrorKind::Other`]).
    pub fn unpacked(word: u32) -> ReadErrors {
        let kind = |device: u32| {
            let nibble = (word >> (4 * device)) & 0xF;
            // the nibble is at most 15: the cast is exact
            (nibble > 0).then(|| ErrorKind::from_code((nibble - 1) as u8))
        };
        ReadErrors {
            clock: kind(0),
            tug: kind(1),
            pose: kind(2),
            tension: kind(3),
            direction: kind(4),
            winch: kind(5),
            offset: kind(6),
        }
    }

    fn devices(&self) -> [Option<ErrorKind>; 7] {
        [
            self.clock,
            self.tug,
            self.pose,
            self.tension,
            self.direction,
            self.winch,
            self.offset,
        ]
    }

    /// [-] true when any read failed.
    pub fn any(&self) -> bool {
        self.clock.is_some()
            || self.tug.is_some()
            || self.pose.is_some()
            || self.tension.is_some()
            || self.direction.is_some()
            || self.winch.is_some()
            || self.offset.is_some()
    }
}

impl Serialize for ReadErrors {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u32(self.packed())
    }
}

/// [-] every nibble of a packed error word is 0 (no error) or 1 + a known kind's code, and
/// the nibbles above the `devices` are 0: the one form the link accepts (a word that
/// would decode into something other than it encodes is refused, not coerced).
fn canonical_error_word(word: u32, devices: u32) -> bool {
    let known = ErrorKind::ALL.len() as u32;
    (0..8).all(|d| {
        let nibble = (word >> (4 * d)) & 0xF;
        if d < devices {
            nibble <= known
        } else {
            nibble == 0
        }
    })
}

impl<'de> Deserialize<'de> for ReadErrors {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let word = u32::deserialize(deserializer)?;
        if canonical_error_word(word, 7) {
            Ok(ReadErrors::unpacked(word))
        } else {
            Err(serde::de::Error::custom("unknown read error kind"))
        }
    }
}

/// Command writes that failed, and how (the driver's [`ErrorKind`]).
///
/// Serialised as one `u8`, four bits per device (winch lowest), coded as in [`ReadErrors`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct WriteErrors {
    /// [-] `Winch::command_rate` returned `Err`
    pub winch: Option<ErrorKind>,
    /// [-] `OffsetActuator::command_position` returned `Err`
    pub offset: Option<ErrorKind>,
}

impl WriteErrors {
    /// [-] true when any write failed.
    pub fn any(&self) -> bool {
        self.winch.is_some() || self.offset.is_some()
    }

    /// [-] the errors packed into one byte (see the type's documentation).
    pub fn packed(&self) -> u8 {
        let code = |e: Option<ErrorKind>| e.map_or(0, |k| k.code().saturating_add(1) & 0xF);
        code(self.offset) << 4 | code(self.winch)
    }

    /// The errors of a [`WriteErrors::packed`] byte.
    pub fn unpacked(byte: u8) -> WriteErrors {
        let kind = |nibble: u8| (nibble > 0).then(|| ErrorKind::from_code(nibble - 1));
        WriteErrors {
            winch: kind(byte & 0xF),
            offset: kind(byte >> 4),
        }
    }
}

impl Serialize for WriteErrors {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u8(self.packed())
    }
}

impl<'de> Deserialize<'de> for WriteErrors {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let byte = u8::deserialize(deserializer)?;
        if canonical_error_word(u32::from(byte), 2) {
            Ok(WriteErrors::unpacked(byte))
        } else {
            Err(serde::de::Error::custom("unknown write error kind"))
        }
    }
}

/// What became of the previous tick's command writes, as the host that wrote them reports.
///
/// A device whose write failed keeps the command it held before. `held_known` false (a
/// host that does not report what it wrote) means: the controller's own commands, less the
/// failed writes, are taken as held.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct WriteReport {
    /// [-] the writes that failed, and how
    pub errors: WriteErrors,
    /// [-] the host reports the commands the devices hold (after their own limits)
    pub held_known: bool,
    /// [m/s] reel rate command the winch holds, positive pays out
    pub reel_rate_m_s: f32,
    /// [m] offset command the stage holds along its first axis
    pub offset_u_m: f32,
    /// [m] offset command the stage holds along its second axis
    pub offset_v_m: f32,
}

/// An operator's telecommand, carried with a tick's inputs (at most one per tick). Each is
/// validated against the current mode: one that is not allowed is refused whole and
/// reported ([`CommandAck`] in the telemetry), never acted on in part.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Telecommand {
    /// Clear a latched Safe (the supervisor's or the operator's): Safe then clears to
    /// Standby as after any fault, once the faults are gone. Refused when not latched.
    ClearSafeLatch,
    /// Go to Safe now and stay there, latched, until [`Telecommand::ClearSafeLatch`].
    /// Refused when Safe is already latched.
    AbortToSafe,
    /// Go to Standby and stay there (drum parked, offset held) until
    /// [`Telecommand::ArmDetumble`]. Refused in Safe and when already held.
    HoldStandby,
    /// End a [`Telecommand::HoldStandby`]: Standby goes on to Check and Detumble. Refused
    /// when not held.
    ArmDetumble,
    /// Set the pre-check's time budget. Only in Standby or Check (before the detumble is
    /// judged), and only within [`PRECHECK_BUDGET_RANGE_S`].
    SetPrecheckBudget {
        /// [s] the new budget
        budget_s: f32,
    },
    /// The tow's burn has ended for good (the tug's guidance knows when it stops the
    /// thrust): Safe, latched, the drum parked but for taking up the slack the pose sensor
    /// confirms, never shorter than `Config::burn_end_take_up_floor_m`; no tension loop
    /// that would reel the bodies together with nothing to hold them apart
    /// (docs/controller.md, "After the burn"). Refused when already sent.
    EndOfBurn,
}

impl Telecommand {
    /// [-] the command's name (kebab-case, as scenarios and the telemetry write it).
    pub fn as_str(&self) -> &'static str {
        match self {
            Telecommand::ClearSafeLatch => "clear-safe-latch",
            Telecommand::AbortToSafe => "abort-to-safe",
            Telecommand::HoldStandby => "hold-standby",
            Telecommand::ArmDetumble => "arm-detumble",
            Telecommand::SetPrecheckBudget { .. } => "set-precheck-budget",
            Telecommand::EndOfBurn => "end-of-burn",
        }
    }
}

impl CommandAck {
    /// [-] `accepted`, or the refusal's name (kebab-case).
    pub fn result_str(&self) -> &'static str {
        match self.refused {
            None => "accepted",
            Some(CommandRefusal::NotLatched) => "not-latched",
            Some(CommandRefusal::AlreadyLatched) => "already-latched",
            Some(CommandRefusal::InSafe) => "in-safe",
            Some(CommandRefusal::AlreadyHeld) => "already-held",
            Some(CommandRefusal::NotHeld) => "not-held",
            Some(CommandRefusal::NotBeforeDetumble) => "not-before-detumble",
            Some(CommandRefusal::OutOfRange) => "out-of-range",
            Some(CommandRefusal::AlreadyEnded) => "already-ended",
        }
    }
}

/// [s] the pre-check budgets a telecommand may set.
pub const PRECHECK_BUDGET_RANGE_S: (f32, f32) = (1.0, 3600.0);

/// Why a telecommand was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CommandRefusal {
    /// `ClearSafeLatch` with Safe not latched
    NotLatched,
    /// `AbortToSafe` with Safe already latched
    AlreadyLatched,
    /// `HoldStandby` in Safe (clear it first)
    InSafe,
    /// `HoldStandby` while already held
    AlreadyHeld,
    /// `ArmDetumble` while not held
    NotHeld,
    /// `SetPrecheckBudget` outside Standby and Check
    NotBeforeDetumble,
    /// `SetPrecheckBudget` with a budget outside the range (or not finite)
    OutOfRange,
    /// `EndOfBurn` when the burn has already ended
    AlreadyEnded,
}

/// A telecommand's acknowledgement, in the telemetry of the tick that carried it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommandAck {
    /// [-] the command
    pub command: Telecommand,
    /// [-] why it was refused (None: accepted and acted on this tick)
    pub refused: Option<CommandRefusal>,
}

/// Everything the controller reads in one tick.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// [µs] controller clock at this tick
    pub t_us: u64,
    /// [-] tug attitude, rate and orbital-frame rate from the tug ADCS
    pub tug: TugAttitudeSample,
    /// [-] debris pose relative to the tug
    pub pose: RelativePoseSample,
    /// [-] tether tension
    pub tension: TensionSample,
    /// [-] tether direction at the tug exit
    pub direction: TetherDirectionSample,
    /// [-] winch length, rate and faults
    pub winch: WinchReading,
    /// [-] offset stage position and faults
    pub offset: OffsetReading,
    /// [m] travel limit per axis the offset stage reports (`OffsetActuator::limits`), the
    /// hardware's own readback; None when unknown (the configured travel is used alone)
    pub offset_travel_m: Option<f32>,
    /// [-] the device reads that returned `Err` this tick, with their kind
    pub read_errors: ReadErrors,
    /// [-] the previous tick's command writes: which failed, what the devices hold
    pub last_write: WriteReport,
    /// [-] an operator's telecommand, if one came with this tick
    pub command: Option<Telecommand>,
}

/// Controller mode.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Waiting for valid sensors and an initialised estimator; commands held at zero.
    #[default]
    Standby,
    /// Estimator converging, pre-check computed; tension loop active, offset at zero.
    Check,
    /// Offset and reel laws suppress the perpendicular spin.
    Detumble,
    /// Stabilised; the same laws keep damping gently.
    Stable,
    /// A fault: offset driven to zero, reel rate to zero.
    Safe,
    /// The pre-check found the tether cannot be held taut through a detumble (a physical
    /// limit: the winch cannot follow the anchor, the tow is too weak, …): no detumble; the
    /// reel keeps the tether taut (tension loop and the anchor's feed-forward, no
    /// modulation), the offset re-centred, and the pre-check is made again every
    /// `TAUT_RECHECK_S` (`docs/controller.md` §5).
    Taut,
}

impl Mode {
    /// Short name for telemetry.
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Standby => "standby",
            Mode::Check => "check",
            Mode::Detumble => "detumble",
            Mode::Stable => "stable",
            Mode::Safe => "safe",
            Mode::Taut => "taut",
        }
    }

    /// [-] numeric code for telemetry (Standby 0 … Safe 4, Taut 5).
    pub fn index(&self) -> u8 {
        match self {
            Mode::Standby => 0,
            Mode::Check => 1,
            Mode::Detumble => 2,
            Mode::Stable => 3,
            Mode::Safe => 4,
            Mode::Taut => 5,
        }
    }
}

/// Defines [`FaultFlags`] from one list, so that the fields, their bit order on the wire
/// and their telemetry names (the field names) can never disagree.
macro_rules! fault_flags {
    ($( $(#[doc = $doc:literal])* $name:ident, )*) => {
        /// Faults the supervisor has raised (true = active).
        ///
        /// Serialised as one `u32`, one bit per flag in field order from the lowest (one
        /// word on the PIL link and in the telemetry record). [`FaultFlags::NAMES`] are the
        /// flags' telemetry names, in the same order.
        ///
        /// ```
        /// use tst_controller::FaultFlags;
        /// let f = FaultFlags { slack: true, clock_frozen: true, ..FaultFlags::default() };
        /// assert_eq!(FaultFlags::from_bits(f.bits()), f);
        /// let names: Vec<&str> = f.active().collect();
        /// assert_eq!(names, ["slack", "clock_frozen"]);
        /// ```
        #[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
        pub struct FaultFlags {
            $( $(#[doc = $doc])* pub $name: bool, )*
        }

        impl FaultFlags {
            /// [-] the snake_case telemetry name of every flag, in field (bit) order.
            pub const NAMES: &'static [&'static str] = &[$(stringify!($name)),*];

            /// [-] the flags as bits, field order from the lowest.
            #[allow(unused_assignments)]
            #[inline(never)]
            pub fn bits(&self) -> u32 {
                let (mut bits, mut bit) = (0u32, 1u32);
                $(
                    if self.$name {
                        bits |= bit;
                    }
                    bit <<= 1;
                )*
                bits
            }

            /// The flags of a [`FaultFlags::bits`] word (bits beyond the known flags are
            /// ignored).
            #[allow(unused_assignments)]
            pub fn from_bits(bits: u32) -> FaultFlags {
                let mut bit = 1u32;
                let mut f = FaultFlags::default();
                $(
                    f.$name = bits & bit != 0;
                    bit <<= 1;
                )*
                f
            }
        }
    };
}

fault_flags! {
    /// [-] the clock went backwards (held for `safe_clear_s`)
    clock_backwards,
    /// [-] clock reads failing beyond `clock_timeout_s`
    clock_read,
    /// [-] no good tug attitude within `tug_timeout_s`
    tug_stale,
    /// [-] no pose sample accepted by the estimator within `pose_timeout_s`
    pose_stale,
    /// [-] no good tension within `tension_timeout_s`
    tension_stale,
    /// [-] the load cell repeats the identical value for `tension_stuck_samples` samples
    /// (a live cell always shows noise: the reading is frozen)
    tension_stuck,
    /// [-] no tether direction (sensor or pose-derived) within `direction_timeout_s`
    direction_stale,
    /// [-] no good winch reading within `winch_timeout_s`
    winch_stale,
    /// [-] no good offset reading within `offset_timeout_s` (offset enabled only)
    offset_stale,
    /// [-] tension above the working limit for `overload_timeout_s`
    tension_overload,
    /// [-] tension below `tension_min_n` for `slack_timeout_s`
    slack,
    /// [-] tension below `break_tension_n` for `break_timeout_s`
    tether_break,
    /// [-] the winch reports stall, runaway or driver fault
    winch_fault,
    /// [-] the offset stage reports a stuck axis (offset enabled only)
    offset_fault,
    /// [-] the clock advanced less than half a tick per tick for `clock_frozen_timeout_s`
    clock_frozen,
    /// [-] the clock jumped forward by more than two ticks (re-synchronised; held for
    /// `safe_clear_s`)
    clock_jump,
    /// [-] pose samples arrive but the estimator accepted none for `pose_rejected_timeout_s`
    pose_rejected,
    /// [-] the winch rate readback departs from the rate the held command gives through the
    /// drive's lag, for `actuator_tracking_timeout_s`
    winch_tracking,
    /// [-] the offset readback departs from the position the held command gives through the
    /// stage's servo, for `actuator_tracking_timeout_s` (offset enabled only)
    offset_tracking,
    /// [-] command writes to the winch or the offset stage (offset enabled only) failing on
    /// two consecutive ticks (`FAULT_DEBOUNCE_TICKS`)
    write_error,
    /// [-] the offset stage has lost its home: its axes are held where they are and never
    /// driven until it is homed again; the reel goes on alone (offset enabled only)
    offset_not_homed,
    /// [-] Safe was entered `safe_latch_entries` times within `safe_latch_window_s` for an
    /// equipment or data fault (not for slack, overload or a break alone): Safe is latched
    /// until the controller is reset
    safe_latched,
}

impl FaultFlags {
    /// [-] true when any fault is active.
    pub fn any(&self) -> bool {
        self.bits() != 0
    }

    /// [-] the tether is slack or broken and nothing else is in doubt (a latched Safe
    /// aside): the winch, its readings and the load cell are trusted, so Safe may take up
    /// the slack (`docs/faults.md`).
    pub fn tether_only(&self) -> bool {
        let tether = FaultFlags {
            slack: self.slack,
            tether_break: self.tether_break,
            safe_latched: self.safe_latched,
            ..FaultFlags::default()
        };
        (self.slack || self.tether_break) && *self == tether
    }

    /// [-] the names of the active flags, in field order.
    pub fn active(&self) -> impl Iterator<Item = &'static str> {
        let bits = self.bits();
        FaultFlags::NAMES
            .iter()
            .enumerate()
            .filter(move |(i, _)| bits >> i & 1 == 1)
            .map(|(_, n)| *n)
    }
}

impl Serialize for FaultFlags {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_u32(self.bits())
    }
}

impl<'de> Deserialize<'de> for FaultFlags {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let bits = u32::deserialize(deserializer)?;
        // a bit beyond the known flags is refused, not dropped: one form per message on
        // the link (found by the link_decode fuzz target, 2026-12-18)
        if u64::from(bits) >> FaultFlags::NAMES.len() == 0 {
            Ok(FaultFlags::from_bits(bits))
        } else {
            Err(serde::de::Error::custom("unknown fault flag"))
        }
    }
}
