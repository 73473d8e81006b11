//! The scenario's traffic knobs that live in SUMO's files. Density is SUMO's own `--scale`;
//! the share of anomalous drivers is the probability of the `anomalous` member of the
//! vType distribution `traffic`, which this module rewrites into a copy of the file.

use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, Writer, XmlVersion};

/// The vType distribution every flow draws its drivers from.
pub const TRAFFIC_DISTRIBUTION: &str = "traffic";
/// Its member that ignores right of way.
pub const ANOMALOUS_VTYPE: &str = "anomalous";

#[derive(Debug, thiserror::Error)]
pub enum DemandError {
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Write(#[from] crate::atomic_file::WriteError),
    #[error("{}: {message}", path.display())]
    Malformed { path: PathBuf, message: String },
    #[error(
        "traffic.anomalous_share is set but none of the additional files ({files}) has a \
         <vTypeDistribution id=\"{TRAFFIC_DISTRIBUTION}\" vTypes=\"... {ANOMALOUS_VTYPE} ...\"> \
         to take the share from"
    )]
    NoDistribution { files: String },
}

/// `additional` with the file that defines the `traffic` distribution replaced by a copy in
/// which `anomalous` has probability `share` (the other members share the rest in their
/// original proportions). A share of 0 leaves the files as they are. Copies are written once
/// to the system's temporary directory, named by their content.
pub fn with_anomalous_share(
    additional: &[PathBuf],
    share: f64,
) -> Result<Vec<PathBuf>, DemandError> {
    if share == 0.0 {
        return Ok(additional.to_vec());
    }
    for (i, path) in additional.iter().enumerate() {
        let text = std::fs::read_to_string(path)
            .map_err(|source| DemandError::Read { path: path.clone(), source })?;
        if let Some(rewritten) = rewrite_share(&text, share)
            .map_err(|message| DemandError::Malformed { path: path.clone(), message })?
        {
            let mut files = additional.to_vec();
            files[i] = write_by_content(path, &rewritten)?;
            return Ok(files);
        }
    }
    let files = additional.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ");
    Err(DemandError::NoDistribution { files })
}

/// The text with the share applied, or `None` when it has no such distribution.
pub fn rewrite_share(text: &str, share: f64) -> Result<Option<String>, String> {
    let mut reader = Reader::from_str(text);
    let mut writer = Writer::new(Vec::new());
    let mut found = false;
    loop {
        let event = reader.read_event().map_err(|e| e.to_string())?;
        let event = match event {
            Event::Empty(tag) if is_traffic_distribution(&tag) => {
                found = true;
                Event::Empty(with_share(&tag, share)?)
            }
            Event::Start(tag) if is_traffic_distribution(&tag) => {
                return Err(format!(
                    "vTypeDistribution {TRAFFIC_DISTRIBUTION:?} must list its members with \
                     vTypes=\"...\" and probabilities=\"...\" attributes (no child elements)"
                ));
            }
            Event::Eof => break,
            other => other,
        };
        writer.write_event(event).map_err(|e| e.to_string())?;
    }
    if !found {
        return Ok(None);
    }
    String::from_utf8(writer.into_inner()).map(Some).map_err(|e| e.to_string())
}

fn attr(tag: &BytesStart<'_>, key: &str) -> Option<String> {
    tag.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == key)
        .and_then(|a| a.normalized_value(XmlVersion::Implicit1_0).ok().map(|v| v.into_owned()))
}

fn is_traffic_distribution(tag: &BytesStart<'_>) -> bool {
    tag.name().as_ref() == "vTypeDistribution"
        && attr(tag, "id").as_deref() == Some(TRAFFIC_DISTRIBUTION)
}

fn with_share(tag: &BytesStart<'_>, share: f64) -> Result<BytesStart<'static>, String> {
    let members: Vec<String> =
        attr(tag, "vTypes").unwrap_or_default().split_whitespace().map(str::to_owned).collect();
    let Some(anomalous) = members.iter().position(|m| m == ANOMALOUS_VTYPE) else {
        return Err(format!(
            "vTypeDistribution {TRAFFIC_DISTRIBUTION:?} has no member {ANOMALOUS_VTYPE:?} in vTypes"
        ));
    };
    let probabilities: Vec<f64> = match attr(tag, "probabilities") {
        Some(p) => p
            .split_whitespace()
            .map(|x| x.parse::<f64>().map_err(|_| format!("probability {x:?} is not a number")))
            .collect::<Result<_, _>>()?,
        None => vec![1.0; members.len()],
    };
    if probabilities.len() != members.len() {
        return Err(format!(
            "vTypeDistribution {TRAFFIC_DISTRIBUTION:?} lists {} vTypes but {} probabilities",
            members.len(),
            probabilities.len()
        ));
    }
    let others: f64 =
        probabilities.iter().enumerate().filter(|(i, _)| *i != anomalous).map(|(_, p)| p).sum();
    let count_others = (members.len() - 1).max(1) as f64;
    let new: Vec<String> = probabilities
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let v = if i == anomalous {
                share
            } else if others > 0.0 {
                (1.0 - share) * p / others
            } else {
                (1.0 - share) / count_others
            };
            // Rounded so that 0.8 * 3 / 4 is written as 0.6, not 0.6000000000000001.
            ((v * 1e9).round() / 1e9).to_string()
        })
        .collect();
    let mut out = BytesStart::new("vTypeDistribution");
    for a in tag.attributes().flatten() {
        if a.key.as_ref() != "probabilities" {
            out.push_attribute(a);
        }
    }
    out.push_attribute(("probabilities", new.join(" ").as_str()));
    Ok(out.into_owned())
}

/// Writes `text` as `<tmp>/cosim/<stem>-<hash>.xml` unless it is there already.
fn write_by_content(original: &Path, text: &str) -> Result<PathBuf, DemandError> {
    let dir = std::env::temp_dir().join("cosim");
    let stem = original.file_name().and_then(|n| n.to_str()).unwrap_or("additional.xml");
    let stem = stem.strip_suffix(".xml").unwrap_or(stem);
    let path = dir.join(format!("{stem}-{:016x}.xml", fnv1a(text.as_bytes())));
    if path.is_file() {
        return Ok(path);
    }
    crate::atomic_file::write_atomically(&path, |w| w.write_all(text.as_bytes()))?;
    Ok(path)
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes
        .iter()
        .fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3))
}
