//! Putting a finished bundle in place with as few observable steps as the platform allows.
//!
//! On Linux and macOS, `renameat2(RENAME_EXCHANGE)` (`renameatx_np(RENAME_SWAP)` on macOS)
//! swaps the new and the old folder in one step, and `RENAME_NOREPLACE` moves a new folder
//! into a free name without ever replacing one that appeared meanwhile. Elsewhere, and on file
//! systems that do not support these flags (`EINVAL`), the fallback is two plain renames: the
//! old bundle goes to a hidden `.<name>.dvti-old-*` sibling first. A process killed between
//! the two leaves nothing at the output path for a moment; the next write finds the old
//! bundle under its hidden name and puts it back (`out_dir::clean_stale`).

use std::io;
use std::path::{Path, PathBuf};

/// True for the errors that mean "this platform or file system cannot do that flag".
#[cfg(any(target_os = "linux", target_os = "android", target_vendor = "apple"))]
fn unsupported(e: &rustix::io::Errno) -> bool {
    matches!(
        *e,
        rustix::io::Errno::INVAL | rustix::io::Errno::NOSYS | rustix::io::Errno::OPNOTSUPP
    )
}

/// Moves `from` to the free path `to`; fails (`AlreadyExists`) if `to` exists.
pub fn rename_no_replace(from: &Path, to: &Path) -> io::Result<()> {
    #[cfg(any(target_os = "linux", target_os = "android", target_vendor = "apple"))]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        match renameat_with(CWD, from, CWD, to, RenameFlags::NOREPLACE) {
            Ok(()) => return Ok(()),
            Err(e) if unsupported(&e) => {}
            Err(e) => return Err(e.into()),
        }
    }
    if to.symlink_metadata().is_ok() {
        return Err(io::Error::new(
            io::ErrorKind::AlreadyExists,
            "the output path appeared during the run",
        ));
    }
    std::fs::rename(from, to)
}

/// Puts the folder `new` at `out`, where a folder already is, and returns where the old one
/// went: `new`'s path after an atomic exchange, or `backup` with the fallback.
pub fn replace(new: &Path, out: &Path, backup: &Path) -> io::Result<PathBuf> {
    #[cfg(any(target_os = "linux", target_os = "android", target_vendor = "apple"))]
    {
        use rustix::fs::{renameat_with, RenameFlags, CWD};
        match renameat_with(CWD, new, CWD, out, RenameFlags::EXCHANGE) {
            Ok(()) => return Ok(new.to_path_buf()),
            Err(e) if unsupported(&e) => {}
            Err(e) => return Err(e.into()),
        }
    }
    replace_in_two_steps(new, out, backup)
}

/// The fallback of [`replace`]: old → `backup`, new → `out`; the old one is put back if the
/// second rename fails.
fn replace_in_two_steps(new: &Path, out: &Path, backup: &Path) -> io::Result<PathBuf> {
    std::fs::rename(out, backup)?;
    if let Err(e) = std::fs::rename(new, out) {
        let _ = std::fs::rename(backup, out);
        return Err(e);
    }
    Ok(backup.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exchange_and_fallback_leave_both_folders() {
        let tmp = tempfile::tempdir().unwrap();
        let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
        std::fs::create_dir(&a).unwrap();
        std::fs::create_dir(&b).unwrap();
        std::fs::write(a.join("new"), "n").unwrap();
        std::fs::write(b.join("old"), "o").unwrap();
        let old = replace(&a, &b, &tmp.path().join("bk")).unwrap();
        assert!(b.join("new").is_file());
        assert!(old.join("old").is_file());
        let (c, d) = (tmp.path().join("c"), tmp.path().join("d"));
        std::fs::create_dir(&c).unwrap();
        std::fs::create_dir(&d).unwrap();
        let bk = tmp.path().join("bk2");
        assert_eq!(replace_in_two_steps(&c, &d, &bk).unwrap(), bk);
        assert!(d.is_dir() && bk.is_dir() && !c.exists());
        assert!(
            rename_no_replace(&bk, &d).is_err(),
            "never over an existing folder"
        );
    }
}
