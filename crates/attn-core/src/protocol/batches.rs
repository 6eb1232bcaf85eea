//! Frames handed from a frame path to a worker thread in batches, without an allocation per
//! batch and without a queue that grows without bound.
//!
//! The live tracker's refits and `attn live`'s map grow a map on a thread of their own from the
//! frames the frame path answers, [`BATCH_FRAMES`](crate::attention::BATCH_FRAMES) at a time (one
//! pass over the cloud per batch). [`batch_channel`] allocates every batch there can be when it
//! is made; the worker hands each batch back, emptied, when it drops it, and the frame path
//! fills it again. At most `queued` full batches wait: a stream piped faster than the worker
//! waits for it, where a live stream, at its own pace, never does.
//!
//! ```
//! use attn_core::protocol::batch_channel;
//!
//! let (mut frames, batches) = batch_channel::<u64>(4, 2);
//! let worker = std::thread::spawn(move || {
//!     let mut sum = 0;
//!     while let Some(batch) = batches.recv() {
//!         sum += batch.iter().sum::<u64>(); // `batch` goes back to the sender when dropped
//!     }
//!     sum
//! });
//! for t in 0..10 {
//!     frames.push(t).unwrap(); // a full batch of 4 is sent
//! }
//! frames.flush().unwrap(); // the last 2
//! drop(frames);
//! assert_eq!(worker.join().unwrap(), 45);
//! ```

use std::sync::Mutex;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

/// The receiver has gone (its thread has stopped).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Disconnected;

impl std::fmt::Display for Disconnected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("the batches' receiver has gone")
    }
}

impl std::error::Error for Disconnected {}

/// The frame path's end of a [`batch_channel`].
#[derive(Debug)]
pub struct BatchSender<T> {
    filling: Vec<T>,
    size: usize,
    full: SyncSender<Vec<T>>,
    /// In a mutex only so that the sender is `Sync` (for Python's objects); the frame path
    /// takes it by `&mut`, without locking.
    spare: Mutex<Receiver<Vec<T>>>,
}

/// The worker's end of a [`batch_channel`].
#[derive(Debug)]
pub struct BatchReceiver<T> {
    full: Receiver<Vec<T>>,
    recycle: SyncSender<Vec<T>>,
}

/// A batch received: its items, handed back to the sender, emptied, when it is dropped.
#[derive(Debug)]
pub struct Batch<'a, T> {
    items: Vec<T>,
    recycle: &'a SyncSender<Vec<T>>,
}

/// A channel of batches of `size` items, at most `queued` of them waiting. It allocates all
/// `queued + 3` batches there can be (the queue's, the one the worker holds, the one being
/// filled and the one being sent) now.
///
/// # Panics
/// If `size` or `queued` is 0.
#[must_use]
pub fn batch_channel<T>(size: usize, queued: usize) -> (BatchSender<T>, BatchReceiver<T>) {
    assert!(size > 0 && queued > 0, "a batch channel needs room");
    let batches = queued + 3;
    let (full, incoming) = sync_channel(queued);
    // room for every batch but the one being filled, and all of them there from the start
    let (recycle, spare) = sync_channel(batches - 1);
    for _ in 1..batches {
        let _ = recycle.try_send(Vec::with_capacity(size));
    }
    let sender = BatchSender { filling: Vec::with_capacity(size), size, full, spare: Mutex::new(spare) };
    (sender, BatchReceiver { full: incoming, recycle })
}

impl<T> BatchSender<T> {
    /// Adds an item; the batch it fills goes to the worker, waiting while `queued` batches
    /// wait, and the next is one the worker has emptied (there always is one).
    ///
    /// # Errors
    /// [`Disconnected`] when the worker has gone (the batch is dropped).
    pub fn push(&mut self, item: T) -> Result<(), Disconnected> {
        self.filling.push(item);
        if self.filling.len() >= self.size { self.flush() } else { Ok(()) }
    }

    /// Sends the items so far (if any) as a batch.
    ///
    /// # Errors
    /// [`Disconnected`] when the worker has gone.
    pub fn flush(&mut self) -> Result<(), Disconnected> {
        if self.filling.is_empty() {
            return Ok(());
        }
        let spare = self.spare.get_mut().unwrap_or_else(std::sync::PoisonError::into_inner).try_recv();
        let next = spare.unwrap_or_else(|_| Vec::with_capacity(self.size));
        let batch = std::mem::replace(&mut self.filling, next);
        self.full.send(batch).map_err(|_| Disconnected)
    }

    /// The items not yet sent.
    #[must_use]
    pub fn pending(&self) -> usize {
        self.filling.len()
    }
}

impl<T> BatchReceiver<T> {
    /// The next batch, waiting for it; `None` once the sender has gone and every batch sent
    /// has been received.
    #[must_use]
    pub fn recv(&self) -> Option<Batch<'_, T>> {
        let items = self.full.recv().ok()?;
        Some(Batch { items, recycle: &self.recycle })
    }
}

impl<T> std::ops::Deref for Batch<'_, T> {
    type Target = [T];
    fn deref(&self) -> &[T] {
        &self.items
    }
}

impl<T> Drop for Batch<'_, T> {
    fn drop(&mut self) {
        let mut items = std::mem::take(&mut self.items);
        items.clear();
        // full (cannot be: it has room for every batch but the one being filled) or the
        // sender gone
        let _ = self.recycle.try_send(items);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_item_arrives_in_order_in_batches_of_the_size() {
        let (mut tx, rx) = batch_channel::<u32>(3, 2);
        let worker = std::thread::spawn(move || {
            let mut seen = Vec::new();
            while let Some(batch) = rx.recv() {
                seen.push(batch.to_vec());
            }
            seen
        });
        for k in 0..8 {
            tx.push(k).unwrap();
        }
        assert_eq!(tx.pending(), 2);
        tx.flush().unwrap();
        drop(tx);
        assert_eq!(worker.join().unwrap(), [vec![0, 1, 2], vec![3, 4, 5], vec![6, 7]]);
    }

    #[test]
    fn the_sender_refills_the_batches_the_receiver_hands_back() {
        let (mut tx, rx) = batch_channel::<u32>(2, 1);
        let mut allocated = std::collections::HashSet::new();
        for round in 0..20 {
            allocated.insert(tx.filling.as_ptr() as usize);
            tx.push(round).unwrap();
            tx.push(round).unwrap();
            drop(rx.recv().unwrap());
        }
        // queued + 3 batches exist, and no more are ever made
        assert!(allocated.len() <= 4, "{} batches", allocated.len());
    }

    #[test]
    fn a_sender_whose_worker_has_gone_says_so() {
        let (mut tx, rx) = batch_channel::<u32>(1, 1);
        drop(rx);
        assert_eq!(tx.push(1), Err(Disconnected));
    }
}
