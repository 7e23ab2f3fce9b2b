//! The record of a simulation: one [`Sample`] per recorded time, gathered in a [`Trajectory`].

use nalgebra::{DVector, Vector3, Vector6};

use super::events::{ContactMode, Event};
use super::state::{PayloadState, State};

/// One recorded time of a [`Trajectory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub time: f64,
    /// Base origin in the world, m.
    pub base_position: Vector3<f64>,
    /// Base orientation, unit quaternion `[x, y, z, w]`.
    pub base_orientation: [f64; 4],
    /// Base twist in the base frame, m/s and rad/s.
    pub base_twist: Vector6<f64>,
    /// Total linear momentum of robot and payload, world axes, N·s.
    pub linear_momentum: Vector3<f64>,
    /// Total angular momentum of robot and payload about the world origin, world axes, N·m·s.
    pub angular_momentum: Vector3<f64>,
    /// Whether the payload is still welded to the robot (false with no payload).
    pub attached: bool,
    /// The free payload after its release (`None` before, or with no payload).
    pub payload: Option<PayloadState>,
    /// The free target before its capture (`None` after it, or with no target).
    pub target: Option<PayloadState>,
}

/// One contact at one recorded time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    /// Off, sticking or sliding.
    pub mode: ContactMode,
    /// The contact force on the robot, world axes, N (zero when off).
    pub force: Vector3<f64>,
}

/// Samples of a simulation, with the joint positions and velocities of each.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    nq: usize,
    samples: Vec<Sample>,
    /// Joint positions and velocities of sample `i` at `i nq .. (i + 1) nq`.
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Contacts of sample `i` at `i nc .. (i + 1) nc`.
    nc: usize,
    contacts: Vec<ContactSample>,
    /// Lock torques of sample `i` (zero for free joints) at `i nq .. (i + 1) nq`.
    lock_torques: Vec<f64>,
    /// The events of the run, in time order.
    pub(super) events: Vec<Event>,
}

impl Trajectory {
    /// An empty record for `nq` joints and `nc` contacts with room for `n` samples (the only
    /// allocation of a run but its events), or the bytes it needs when they cannot be
    /// allocated (never an abort).
    pub(super) fn try_with_capacity(nq: usize, nc: usize, n: usize) -> Result<Self, u128> {
        let bytes = Self::bytes(nq, nc, n);
        let mut t = Trajectory { nq, nc, ..Default::default() };
        let joints = n.checked_mul(nq).ok_or(bytes)?;
        // One probe of the whole size first: with overcommit, parts that each fit could
        // together exceed the memory and fail later, page by page, in the kernel.
        let probe = usize::try_from(bytes).map_err(|_| bytes)?;
        let mut whole = Vec::<u8>::new();
        whole.try_reserve_exact(probe).map_err(|_| bytes)?;
        drop(std::hint::black_box(whole));
        t.samples.try_reserve_exact(n).map_err(|_| bytes)?;
        t.q.try_reserve_exact(joints).map_err(|_| bytes)?;
        t.qd.try_reserve_exact(joints).map_err(|_| bytes)?;
        t.contacts.try_reserve_exact(n.checked_mul(nc).ok_or(bytes)?).map_err(|_| bytes)?;
        t.lock_torques.try_reserve_exact(joints).map_err(|_| bytes)?;
        Ok(t)
    }

    /// Bytes of a record of `n` samples for `nq` joints and `nc` contacts.
    pub(super) fn bytes(nq: usize, nc: usize, n: usize) -> u128 {
        let contacts = nc as u128 * std::mem::size_of::<ContactSample>() as u128;
        n as u128 * (std::mem::size_of::<Sample>() as u128 + 24 * nq as u128 + contacts)
    }

    /// Appends a sample with its joint positions `q` and velocities `qd` (length `nq` each),
    /// its `nc` contacts and its lock torques (length `nq`).
    pub(super) fn push(&mut self, sample: Sample, q: &[f64], qd: &[f64], contacts: impl Iterator<Item = ContactSample>, lock_torques: &[f64]) {
        debug_assert!(q.len() == self.nq && qd.len() == self.nq);
        self.samples.push(sample);
        self.q.extend_from_slice(q);
        self.qd.extend_from_slice(qd);
        let before = self.contacts.len();
        self.contacts.extend(contacts);
        debug_assert_eq!(self.contacts.len() - before, self.nc);
        self.lock_torques.extend_from_slice(lock_torques);
    }

    /// The contacts of sample `i`, in the order given to the simulator. Panics if `i >= len()`.
    pub fn contacts(&self, i: usize) -> &[ContactSample] {
        &self.contacts[i * self.nc..(i + 1) * self.nc]
    }
    /// The lock torques of sample `i` (N·m or N; zero for free joints). Panics if `i >= len()`.
    pub fn lock_torques(&self, i: usize) -> &[f64] {
        &self.lock_torques[i * self.nq..(i + 1) * self.nq]
    }
    /// The events of the run, in time order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.samples.len()
    }
    /// Whether there is no sample.
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
    /// The samples, in time order.
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }
    /// Joint positions of sample `i`, rad (m). Panics if `i >= len()`, like slice indexing.
    pub fn q(&self, i: usize) -> &[f64] {
        &self.q[i * self.nq..(i + 1) * self.nq]
    }
    /// Joint velocities of sample `i`, rad/s (m/s). Panics if `i >= len()`.
    pub fn qd(&self, i: usize) -> &[f64] {
        &self.qd[i * self.nq..(i + 1) * self.nq]
    }
    /// The robot's [`State`] at sample `i` (allocates). Panics if `i >= len()`.
    pub fn state(&self, i: usize) -> State {
        let s = &self.samples[i];
        State {
            base_position: s.base_position,
            base_orientation: s.base_orientation,
            base_twist: s.base_twist,
            q: DVector::from_column_slice(self.q(i)),
            qd: DVector::from_column_slice(self.qd(i)),
        }
    }
}
