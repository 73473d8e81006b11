//! Every output file cosim writes goes through [`write_atomically`], the one owner of the rule
//! for how a target is written:
//!
//! - a new path or a regular file: a temporary file beside it, flushed, synced and renamed over
//!   it, so a reader sees the old content whole or the new content whole, never half (a crash
//!   or Ctrl-C midway leaves the old file, or none);
//! - a symbolic link: resolved first (through every link in the chain), then the rule applies to
//!   its final target, so the link stays a link and its target gets the new content;
//! - anything else that exists (a FIFO, a character device such as `/dev/null`, a socket): opened
//!   and written directly, never renamed over — a rename would replace the node with a plain file.
//!
//! Writers whose library writes only to a path of its own choosing (libtorch's checkpoints,
//! plotters' PNG and GIF files) use [`write_via_scratch`]: the library writes a scratch file in
//! a private temporary folder, whose bytes then go through the same rule.

use std::fs::{self, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

/// Symbolic links followed before giving up, as the kernel's own limit (`ELOOP`).
const MAX_LINKS: usize = 40;

/// An output file that could not be written: the path asked for, what failed, and why.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {}: {step}: {source}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    /// What was being done, naming the file or folder involved (e.g. "cannot create a
    /// temporary file in its folder /x").
    pub step: String,
    pub source: io::Error,
}

/// Writes `path` with what `fill` writes to a buffered writer, by the module's rule: renamed
/// into place for a new path or a regular file (missing folders are created), written directly
/// for a FIFO or a device, through to the target for a symbolic link.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), WriteError> {
    let fail = |step: String| move |source| WriteError { path: path.to_owned(), step, source };
    let target = resolve_links(path).map_err(fail("cannot resolve its symbolic link".into()))?;
    let it = if target == path {
        "it".to_owned()
    } else {
        format!("the target of its link, {},", target.display())
    };
    let rejoin = |(step, source)| WriteError { path: path.to_owned(), step, source };
    match fs::metadata(&target) {
        Ok(meta) if meta.is_dir() => {
            Err(fail(format!("{it} is a folder"))(io::ErrorKind::IsADirectory.into()))
        }
        Ok(meta) if !meta.is_file() => {
            let file = OpenOptions::new()
                .write(true)
                .open(&target)
                .map_err(fail(format!("cannot open {it} for writing")))?;
            let mut writer = BufWriter::new(file);
            fill(&mut writer)
                .and_then(|()| writer.flush())
                .map_err(fail(format!("writing to {}", it.trim_end_matches(','))))
        }
        Ok(meta) => replace(&target, Some(meta.permissions()), fill).map_err(rejoin),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            replace(&target, None, fill).map_err(rejoin)
        }
        Err(e) => Err(fail(format!("cannot inspect {it}"))(e)),
    }
}

/// Writes `path` with a file that `produce` makes at the scratch path it is given (in a private
/// temporary folder, named `scratch.EXT` for libraries that choose the format by extension),
/// then copies it through [`write_atomically`]. `produce`'s own error is returned as is.
pub fn write_via_scratch<E: From<WriteError>>(
    path: &Path,
    extension: &str,
    produce: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    let scratch_dir = tempfile::tempdir().map_err(|source| WriteError {
        path: path.to_owned(),
        step: format!("cannot create a scratch folder in {}", std::env::temp_dir().display()),
        source,
    })?;
    let scratch = scratch_dir.path().join(format!("scratch.{extension}"));
    produce(&scratch)?;
    let mut file = fs::File::open(&scratch).map_err(|source| WriteError {
        path: path.to_owned(),
        step: format!("cannot read back its scratch file {}", scratch.display()),
        source,
    })?;
    write_atomically(path, |w| io::copy(&mut file, w).map(drop))?;
    Ok(())
}

/// `path` with every symbolic link in the chain at its end replaced by what it points at (a
/// relative link counts from the link's own folder); `path` itself when it is no link.
fn resolve_links(path: &Path) -> io::Result<PathBuf> {
    let mut current = path.to_owned();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&current) {
            Ok(meta) if meta.file_type().is_symlink() => {
                let pointed = fs::read_link(&current)?;
                current = match current.parent() {
                    Some(folder) if pointed.is_relative() => folder.join(pointed),
                    _ => pointed,
                };
            }
            _ => return Ok(current),
        }
    }
    Err(io::Error::other(format!("more than {MAX_LINKS} symbolic links in a chain")))
}

/// Writes the regular file (or new path) `target` through a temporary file beside it, renamed
/// into place. A replaced file keeps its permissions; a new one gets 0666 less the umask, as
/// any program's new file does.
fn replace(
    target: &Path,
    permissions: Option<fs::Permissions>,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> Result<(), (String, io::Error)> {
    let folder = match target.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    fs::create_dir_all(folder)
        .map_err(|e| (format!("cannot create its folder {}", folder.display()), e))?;
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".tmp")
        .permissions(fs::Permissions::from_mode(0o666))
        .tempfile_in(folder)
        .map_err(|e| {
            (format!("cannot create a temporary file in its folder {}", folder.display()), e)
        })?;
    let writing = |e| (format!("writing its temporary file {}", tmp.path().display()), e);
    if let Some(permissions) = permissions {
        tmp.as_file().set_permissions(permissions).map_err(writing)?;
    }
    {
        let mut writer = BufWriter::new(tmp.as_file());
        fill(&mut writer).map_err(writing)?;
        writer.flush().map_err(writing)?;
    }
    tmp.as_file().sync_all().map_err(writing)?;
    tmp.persist(target).map_err(|e| {
        (format!("cannot rename its temporary file into place in {}", folder.display()), e.error)
    })?;
    Ok(())
}
