//! Atomic file replacement: write a temporary file beside the target, sync it, rename it over.
//!
//! A reader of the target sees either the old contents or the complete new ones, never a torn file,
//! and a failed write (an error from the producer, a full disk, a panic) leaves the old file as it
//! was. Every writer in [`crate::output`] goes through [`write_atomically`].

use std::ffi::OsString;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{is_separator, Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Mutex, MutexGuard};

use super::error::WriteError;

/// Capacity of the buffer between the producer and the temporary file.
const BUFFER_CAPACITY: usize = 1 << 20;

/// How many temporary names to try before giving up (each collision is a stale file of an
/// earlier process that had our pid, or a concurrent writer of the same target).
const TEMP_ATTEMPTS: u64 = 64;

/// Process-wide counter making temporary names unique among this process's threads.
static NEXT_TEMP: AtomicU64 = AtomicU64::new(0);

/// The temporary files of the writes in progress. A write is registered while its file is
/// created and unregistered while it is renamed or removed, both under this lock, so that
/// [`remove_temp_files_then`] (a signal handler) sees every temporary file that exists.
static IN_FLIGHT: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn in_flight() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic while holding the lock leaves the list as valid as before: use it anyway.
    IN_FLIGHT.lock().unwrap_or_else(|e| e.into_inner())
}

/// Removes the temporary file of every write in progress (in any thread), then runs `then` with
/// their number while no write can start, finish or clean up: the registry stays locked until
/// `then` returns. For a signal handler that ends the process in `then` (Ctrl-C): afterwards no
/// temporary file is left and every target is either untouched or completely replaced.
pub fn remove_temp_files_then<T>(then: impl FnOnce(usize) -> T) -> T {
    remove_matching_then(|_| true, then)
}

/// [`remove_temp_files_then`] for the temporary files `select` picks (tests pick their own).
fn remove_matching_then<T>(select: impl Fn(&Path) -> bool, then: impl FnOnce(usize) -> T) -> T {
    let mut list = in_flight();
    let before = list.len();
    list.retain(|temp| {
        if select(temp) {
            let _ = fs::remove_file(temp);
            false
        } else {
            true
        }
    });
    let n = before - list.len();
    then(n)
}

/// Checks that `path` can be the target of a write, without touching the file system beyond
/// looking: it has a file name, is not a directory, and its parent directory exists.
///
/// The writers call this first; a CLI can call it too, before hours of work, so that a bad
/// `--output` fails at once.
///
/// # Errors
/// [`WriteError::NoFileName`], [`WriteError::IsDirectory`], [`WriteError::MissingParent`] or
/// [`WriteError::ParentNotDirectory`].
pub fn check_target(path: &Path) -> Result<(), WriteError> {
    let (parent, _) = check_target_itself(path)?;
    match parent_error(path, parent) {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The checks of [`check_target`] on `path` itself (one `lstat`, and a `stat` only for a
/// symbolic link): the directory that will hold the temporary file, and what is at `path` now.
fn check_target_itself(path: &Path) -> Result<(&Path, Option<fs::Metadata>), WriteError> {
    let owned = || path.to_path_buf();
    let ends_in_separator = path
        .as_os_str()
        .as_encoded_bytes()
        .last()
        .is_some_and(|&b| is_separator(char::from(b)));
    if ends_in_separator {
        return Err(WriteError::IsDirectory { path: owned() });
    }
    if path.file_name().is_none() {
        return Err(WriteError::NoFileName { path: owned() });
    }
    let existing = fs::symlink_metadata(path).ok();
    let is_dir = existing.as_ref().is_some_and(|m| {
        m.is_dir() || (m.file_type().is_symlink() && fs::metadata(path).is_ok_and(|t| t.is_dir()))
    });
    if is_dir {
        return Err(WriteError::IsDirectory { path: owned() });
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Ok((parent, existing))
}

/// Why `parent` cannot hold `path`'s temporary file, if it cannot: missing, or not a directory.
fn parent_error(path: &Path, parent: &Path) -> Option<WriteError> {
    match fs::metadata(parent) {
        Ok(m) if m.is_dir() => None,
        Ok(_) => Some(WriteError::ParentNotDirectory {
            path: path.to_path_buf(),
            parent: parent.to_path_buf(),
        }),
        Err(_) => Some(WriteError::MissingParent {
            path: path.to_path_buf(),
            parent: parent.to_path_buf(),
        }),
    }
}

/// Writes `path` atomically with the bytes that `f` produces.
///
/// `f` writes into a buffered temporary file `.<name>.crownshape-<pid>-<n>.tmp` created (never
/// clobbering anything) in the target's own directory, so the final `rename` stays on one file
/// system. After `f` returns `Ok`, the buffer is flushed, the file is synced to disk and renamed over
/// `path`; an existing target's permissions are carried over. On any error, and if `f` panics, the
/// temporary file is removed and an existing target is left byte for byte as it was.
///
/// A symbolic link at `path` is replaced by a regular file, not written through.
///
/// # Errors
/// Those of [`check_target`], then [`WriteError::CreateTemp`], [`WriteError::Write`] (including
/// the error `f` returns), [`WriteError::Sync`] or [`WriteError::Rename`].
pub fn write_atomically(
    path: &Path,
    f: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), WriteError> {
    write_atomically_with(path, true, f)
}

/// `value` as pretty-printed JSON ending in a newline, written atomically and flushed to disk
/// when `sync` is set: the form of every report the crate writes.
///
/// # Errors
/// As [`write_atomically`]; a value serde cannot write is a [`WriteError::Write`].
pub fn write_json<T: serde::Serialize + ?Sized>(
    path: &Path,
    value: &T,
    sync: bool,
) -> Result<(), WriteError> {
    write_atomically_with(path, sync, |w| {
        serde_json::to_writer_pretty(&mut *w, value).map_err(io::Error::other)?;
        w.write_all(b"\n")
    })
}

/// [`write_atomically`], flushing the file and its folder to disk only when `sync` is set (see
/// [`super::WriteOptions::no_sync`]).
///
/// # Errors
/// As [`write_atomically`].
pub(crate) fn write_atomically_with(
    path: &Path,
    sync: bool,
    f: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), WriteError> {
    // The parent directory is looked at only if the temporary file cannot be made in it: a
    // forest writes thousands of files into one directory.
    let (dir, existing) = check_target_itself(path)?;
    let old_permissions = existing.filter(|m| m.is_file()).map(|m| m.permissions());

    let (file, temp) = {
        let mut list = in_flight();
        let (file, temp) = create_temp(path, dir, &NEXT_TEMP)?;
        list.push(temp.clone());
        (file, temp)
    };
    // Declared before the writer, so it is dropped after it: the file is closed before removal.
    let mut guard = TempGuard {
        path: temp,
        armed: true,
    };
    let fail = |source: io::Error, guard: &TempGuard| WriteError::Write {
        path: path.to_path_buf(),
        temp: guard.path.clone(),
        source,
    };

    let mut writer = BufWriter::with_capacity(BUFFER_CAPACITY, file);
    f(&mut writer).map_err(|e| fail(e, &guard))?;
    let file = writer
        .into_inner()
        .map_err(|e| fail(e.into_error(), &guard))?;
    if sync {
        file.sync_all().map_err(|source| WriteError::Sync {
            path: path.to_path_buf(),
            temp: guard.path.clone(),
            source,
        })?;
    }
    drop(file);

    if let Some(permissions) = old_permissions {
        // Best effort: failing to copy the mode is no reason to fail the write.
        let _ = fs::set_permissions(&guard.path, permissions);
    }
    if !in_flight().contains(&guard.path) {
        // Removed by `remove_temp_files_then`: the process is ending; do not rename.
        guard.armed = false;
        return Err(WriteError::Write {
            path: path.to_path_buf(),
            temp: guard.path.clone(),
            source: io::Error::new(io::ErrorKind::Interrupted, "interrupted"),
        });
    }
    // Renamed outside the registry's lock, which threads writing side by side would otherwise
    // queue on. If `remove_temp_files_then` runs meanwhile, the rename is atomic either way: it
    // finds the complete file renamed (and removes nothing), or removes it first (and the rename
    // fails, leaving the target as it was).
    fs::rename(&guard.path, path).map_err(|source| WriteError::Rename {
        path: path.to_path_buf(),
        temp: guard.path.clone(),
        source,
    })?;
    in_flight().retain(|p| p != &guard.path);
    guard.armed = false;
    if sync {
        sync_dir(dir);
    }
    Ok(())
}

/// Creates a fresh temporary file for `target` in `dir`, numbering names from `counter`.
fn create_temp(
    target: &Path,
    dir: &Path,
    counter: &AtomicU64,
) -> Result<(File, PathBuf), WriteError> {
    let name = target.file_name().unwrap_or(target.as_os_str());
    static PID: std::sync::OnceLock<u32> = std::sync::OnceLock::new();
    let pid = *PID.get_or_init(std::process::id);
    let mut attempt = 0;
    loop {
        let n = counter.fetch_add(1, Ordering::Relaxed);
        let mut temp_name = OsString::with_capacity(name.len() + 40);
        temp_name.push(".");
        temp_name.push(name);
        temp_name.push(format!(".crownshape-{pid}-{n}.tmp"));
        let temp = dir.join(temp_name);
        match OpenOptions::new().write(true).create_new(true).open(&temp) {
            Ok(file) => return Ok((file, temp)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists && attempt + 1 < TEMP_ATTEMPTS => {
                attempt += 1;
            }
            Err(source) => {
                // A missing or wrong parent, named as such.
                let kind = source.kind();
                let parent = matches!(kind, io::ErrorKind::NotFound | io::ErrorKind::NotADirectory)
                    .then(|| parent_error(target, dir))
                    .flatten();
                return Err(parent.unwrap_or(WriteError::CreateTemp {
                    path: target.to_path_buf(),
                    temp,
                    source,
                }));
            }
        }
    }
}

/// Removes the temporary file when dropped, unless disarmed after the rename.
struct TempGuard {
    path: PathBuf,
    armed: bool,
}

impl Drop for TempGuard {
    fn drop(&mut self) {
        if self.armed {
            let mut list = in_flight();
            // Nothing better to do if this fails: the original error is the one to report.
            let _ = fs::remove_file(&self.path);
            list.retain(|p| p != &self.path);
        }
    }
}

/// Syncs the directory entry of the rename to disk, where the platform allows it (best effort:
/// the target is already in place).
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Whether `a` and `b` name the same existing file (so a CLI can refuse to overwrite its input).
///
/// Both paths are canonicalized (symbolic links, `.` and `..` resolved); on Unix two names of one
/// inode (hard links) also count as the same file. When either path does not exist they are the
/// same only if they are spelled identically.
pub fn same_file(a: &Path, b: &Path) -> bool {
    match (fs::canonicalize(a), fs::canonicalize(b)) {
        (Ok(ca), Ok(cb)) => ca == cb || same_inode(&ca, &cb),
        _ => a == b,
    }
}

#[cfg(unix)]
fn same_inode(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(a), fs::metadata(b)) {
        (Ok(ma), Ok(mb)) => ma.dev() == mb.dev() && ma.ino() == mb.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_inode(_: &Path, _: &Path) -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names in `dir`, sorted.
    fn listing(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .expect("read_dir")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn writes_and_replaces() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("out.txt");
        write_atomically(&target, |w| w.write_all(b"first")).expect("first write");
        assert_eq!(fs::read(&target).expect("read"), b"first");
        write_atomically(&target, |w| w.write_all(b"second, longer")).expect("second write");
        assert_eq!(fs::read(&target).expect("read"), b"second, longer");
        assert_eq!(listing(dir.path()), ["out.txt"]);
    }

    #[test]
    fn temp_file_is_hidden_beside_target_and_named_after_it() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("mesh.ply");
        let mut seen = Vec::new();
        write_atomically(&target, |w| {
            seen = listing(dir.path());
            w.write_all(b"x")
        })
        .expect("write");
        assert_eq!(seen.len(), 1, "{seen:?}");
        let prefix = format!(".mesh.ply.crownshape-{}-", std::process::id());
        let temp = &seen[0];
        assert!(
            temp.starts_with(&prefix) && temp.ends_with(".tmp"),
            "{temp}"
        );
        let n = &temp[prefix.len()..temp.len() - ".tmp".len()];
        assert!(n.parse::<u64>().is_ok(), "{temp}");
        assert_eq!(listing(dir.path()), ["mesh.ply"]);
    }

    #[test]
    fn failing_closure_leaves_old_file_and_no_temp() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("keep.obj");
        let old: Vec<u8> = (0..=255u8).cycle().take(3 * BUFFER_CAPACITY).collect();
        fs::write(&target, &old).expect("seed");
        // Write more than the buffer holds, so part of it reaches the temporary file, then fail.
        let err = write_atomically(&target, |w| {
            w.write_all(&vec![b'z'; 2 * BUFFER_CAPACITY])?;
            Err(io::Error::other("producer gave up"))
        })
        .expect_err("must fail");
        match &err {
            WriteError::Write { path, source, .. } => {
                assert_eq!(path, &target);
                assert_eq!(source.to_string(), "producer gave up");
            }
            other => panic!("unexpected {other:?}"),
        }
        assert_eq!(fs::read(&target).expect("read"), old);
        assert_eq!(listing(dir.path()), ["keep.obj"]);
    }

    #[test]
    fn failing_closure_without_target_creates_nothing() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("new.off");
        let err = write_atomically(&target, |_| Err(io::Error::other("no"))).expect_err("fails");
        assert!(matches!(err, WriteError::Write { .. }), "{err:?}");
        assert!(listing(dir.path()).is_empty());
    }

    #[test]
    fn panicking_closure_removes_temp() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("p.xyz");
        fs::write(&target, b"old").expect("seed");
        let result = std::panic::catch_unwind(|| {
            let _ = write_atomically(&target, |w| {
                w.write_all(b"partial")?;
                panic!("producer panicked");
            });
        });
        assert!(result.is_err());
        assert_eq!(fs::read(&target).expect("read"), b"old");
        assert_eq!(listing(dir.path()), ["p.xyz"]);
    }

    #[test]
    fn temp_files_in_flight_are_removed_on_request_and_the_write_then_fails() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("sig.ply");
        fs::write(&target, b"previous").expect("seed");
        let err = write_atomically(&target, |w| {
            w.write_all(b"partial")?;
            // What a signal handler does mid-write (here without ending the process).
            // Only this test's files: other tests write in parallel.
            let removed = remove_matching_then(|p| p.starts_with(dir.path()), |n| n);
            assert_eq!(removed, 1);
            assert_eq!(listing(dir.path()), ["sig.ply"]);
            w.write_all(b" more")
        })
        .expect_err("the write is abandoned");
        assert!(matches!(err, WriteError::Write { .. }), "{err:?}");
        assert_eq!(fs::read(&target).expect("read"), b"previous");
        assert_eq!(listing(dir.path()), ["sig.ply"]);
        // Later writes work as before.
        write_atomically(&target, |w| w.write_all(b"new")).expect("write");
        assert_eq!(fs::read(&target).expect("read"), b"new");
    }

    #[test]
    fn directory_target_is_an_error() {
        let dir = tempfile::tempdir().expect("tempdir");
        let sub = dir.path().join("sub");
        fs::create_dir(&sub).expect("mkdir");
        let err = write_atomically(&sub, |w| w.write_all(b"x")).expect_err("dir");
        assert!(
            matches!(&err, WriteError::IsDirectory { path } if path == &sub),
            "{err:?}"
        );
        assert!(err.to_string().contains("is a directory"), "{err}");

        let mut slash = sub.clone().into_os_string();
        slash.push("/");
        let missing_dir = dir.path().join("nope/");
        for p in [PathBuf::from(slash), missing_dir] {
            let err = write_atomically(&p, |w| w.write_all(b"x")).expect_err("trailing slash");
            assert!(matches!(err, WriteError::IsDirectory { .. }), "{err:?}");
        }
        assert_eq!(listing(dir.path()), ["sub"]);
        assert!(listing(&sub).is_empty());
    }

    #[test]
    fn no_file_name_is_an_error() {
        for p in ["", "..", "/"] {
            let err = check_target(Path::new(p)).expect_err(p);
            assert!(
                matches!(
                    err,
                    WriteError::NoFileName { .. } | WriteError::IsDirectory { .. }
                ),
                "{p:?}: {err:?}"
            );
        }
    }

    #[test]
    fn missing_parent_is_an_error() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("no").join("such").join("dir.ply");
        let err = write_atomically(&target, |w| w.write_all(b"x")).expect_err("missing");
        match &err {
            WriteError::MissingParent { path, parent } => {
                assert_eq!(path, &target);
                assert_eq!(parent, &dir.path().join("no").join("such"));
            }
            other => panic!("unexpected {other:?}"),
        }
        let msg = err.to_string();
        assert!(
            msg.contains("dir.ply") && msg.contains("does not exist"),
            "{msg}"
        );
        assert!(listing(dir.path()).is_empty());
    }

    #[test]
    fn parent_that_is_a_file_is_an_error() {
        let dir = tempfile::tempdir().expect("tempdir");
        let file = dir.path().join("plain");
        fs::write(&file, b"x").expect("seed");
        let err = check_target(&file.join("out.ply")).expect_err("parent is a file");
        assert!(
            matches!(err, WriteError::ParentNotDirectory { .. }),
            "{err:?}"
        );
    }

    #[test]
    fn relative_target_in_current_directory_is_accepted() {
        // "name" alone has an empty parent, which means the current directory.
        assert!(check_target(Path::new("crownshape-check-target-probe.ply")).is_ok());
    }

    #[test]
    fn create_temp_never_clobbers() {
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("t.ply");
        let counter = AtomicU64::new(0);
        let squatter = dir
            .path()
            .join(format!(".t.ply.crownshape-{}-0.tmp", std::process::id()));
        fs::write(&squatter, b"someone else's").expect("seed");
        let (file, temp) = create_temp(&target, dir.path(), &counter).expect("temp");
        drop(file);
        assert_ne!(temp, squatter);
        assert!(
            temp.to_string_lossy().ends_with("-1.tmp"),
            "{}",
            temp.display()
        );
        assert_eq!(fs::read(&squatter).expect("read"), b"someone else's");
    }

    #[test]
    fn create_temp_gives_up_with_a_named_error() {
        let dir = tempfile::tempdir().expect("tempdir");
        // Every name it may try is taken.
        let target = dir.path().join("t.ply");
        for n in 0..TEMP_ATTEMPTS {
            let squatter = format!(".t.ply.crownshape-{}-{n}.tmp", std::process::id());
            fs::write(dir.path().join(squatter), b"taken").expect("seed");
        }
        let err = create_temp(&target, dir.path(), &AtomicU64::new(0)).expect_err("all taken");
        assert!(matches!(err, WriteError::CreateTemp { .. }), "{err:?}");
        // A folder that is not there is named as the missing parent.
        let missing = dir.path().join("missing");
        let err =
            create_temp(&missing.join("t.ply"), &missing, &AtomicU64::new(0)).expect_err("no dir");
        assert!(matches!(err, WriteError::MissingParent { .. }), "{err:?}");
    }

    #[cfg(unix)]
    #[test]
    fn permissions_of_existing_target_are_kept() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().expect("tempdir");
        let target = dir.path().join("perm.txt");
        fs::write(&target, b"old").expect("seed");
        fs::set_permissions(&target, fs::Permissions::from_mode(0o640)).expect("chmod");
        write_atomically(&target, |w| w.write_all(b"new")).expect("write");
        let mode = fs::metadata(&target).expect("meta").permissions().mode();
        assert_eq!(mode & 0o777, 0o640);
    }

    #[test]
    fn same_file_sees_through_spellings() {
        let dir = tempfile::tempdir().expect("tempdir");
        let a = dir.path().join("a.xyz");
        let b = dir.path().join("b.xyz");
        fs::write(&a, b"1 2 3\n").expect("seed a");
        fs::write(&b, b"1 2 3\n").expect("seed b");
        fs::create_dir(dir.path().join("sub")).expect("mkdir");
        let roundabout = dir.path().join("sub").join("..").join(".").join("a.xyz");
        assert!(same_file(&a, &a));
        assert!(same_file(&a, &roundabout));
        assert!(!same_file(&a, &b));
        let missing = dir.path().join("missing.ply");
        assert!(!same_file(&a, &missing));
        assert!(same_file(&missing, &missing));
        #[cfg(unix)]
        {
            let link = dir.path().join("link.xyz");
            std::os::unix::fs::symlink(&a, &link).expect("symlink");
            assert!(same_file(&link, &a));
            let hard = dir.path().join("hard.xyz");
            fs::hard_link(&a, &hard).expect("hard link");
            assert!(same_file(&hard, &a));
        }
    }
}
