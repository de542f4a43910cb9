//! What a long-lived process (`dunetess view`) keeps of the files its scenes read, so
//! that a new view of the same data costs the view's work only. A one-shot render makes
//! an empty memo and reads everything, as before; both give the same values, since the
//! memo holds exactly what the read produced.
//!
//! Entries are keyed by the resolved file and its modification time, so a file written
//! again (a pipeline run while a viewer is open) is read again. The memo holds at most
//! [`Memo::CAPACITY`] entries and forgets all of them when full: a viewer shows a handful
//! of surveys, and forgetting is only a slower next frame.

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::SystemTime;

/// Values read from files, shared between the views that use them.
#[derive(Debug)]
pub struct Memo<T> {
    map: Mutex<HashMap<String, Arc<T>>>,
}

impl<T> Default for Memo<T> {
    fn default() -> Memo<T> {
        Memo {
            map: Mutex::new(HashMap::new()),
        }
    }
}

impl<T> Memo<T> {
    /// The most entries held at once.
    pub const CAPACITY: usize = 32;

    /// The value under `key`, or what `read` gives, kept under `key` if it succeeds.
    /// `read` runs outside the lock, so two views that miss at once may both read; the
    /// later insert wins, with an equal value.
    pub fn get_or_try<E>(
        &self,
        key: String,
        read: impl FnOnce() -> Result<T, E>,
    ) -> Result<Arc<T>, E> {
        if let Some(v) = self.lock().get(&key) {
            return Ok(Arc::clone(v));
        }
        let v = Arc::new(read()?);
        let mut map = self.lock();
        if map.len() >= Self::CAPACITY {
            map.clear();
        }
        map.insert(key, Arc::clone(&v));
        Ok(v)
    }

    /// How many entries are held.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    /// Whether nothing is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<String, Arc<T>>> {
        // A read that panicked elsewhere leaves the map consistent: entries are whole.
        self.map
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// The key of a read: its resolved path, its modification time where the file system
/// gives one, and what else the read depends on.
pub fn key(path: &Path, extra: &str) -> String {
    let modified = std::fs::metadata(path)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.duration_since(SystemTime::UNIX_EPOCH).ok())
        .map_or(0, |d| d.as_nanos());
    format!("{}\u{0}{modified}\u{0}{extra}", path.display())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_once_and_forgets_when_full() {
        let memo = Memo::<usize>::default();
        let mut reads = 0;
        for _ in 0..3 {
            let v = memo
                .get_or_try::<()>("a".into(), || {
                    reads += 1;
                    Ok(7)
                })
                .unwrap();
            assert_eq!(*v, 7);
        }
        assert_eq!(reads, 1);
        assert!(
            memo.get_or_try("b".into(), || Err::<usize, _>("bad"))
                .is_err()
        );
        assert_eq!(memo.len(), 1, "a failed read is not kept");
        for k in 0..Memo::<usize>::CAPACITY * 2 {
            memo.get_or_try::<()>(k.to_string(), || Ok(k)).unwrap();
        }
        assert!(memo.len() <= Memo::<usize>::CAPACITY);
    }

    #[test]
    fn a_rewritten_file_has_a_new_key() {
        let dir = std::env::temp_dir().join(format!("dunetess-memo-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("x");
        std::fs::write(&f, "1").unwrap();
        let a = key(&f, "");
        std::thread::sleep(std::time::Duration::from_millis(20));
        std::fs::write(&f, "2").unwrap();
        let b = key(&f, "");
        assert_ne!(a, b);
        assert_ne!(key(&f, "x"), key(&f, "y"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
