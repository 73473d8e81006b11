//! The one reader of SUMO's XML files (nets, routes, additionals, outputs): every element's
//! name and attributes, with errors that name the file and the byte offset.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesStart, Event};
use quick_xml::{Reader, XmlVersion};

/// An XML file that could not be read or parsed.
#[derive(Debug, thiserror::Error)]
pub enum XmlError {
    #[error("cannot read {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("{} is not well-formed XML (near byte {offset}): {message}", path.display())]
    Malformed { path: PathBuf, offset: u64, message: String },
}

/// One element's name and its attributes, unescaped.
pub struct Element {
    pub name: String,
    pub attrs: HashMap<String, String>,
    /// `true` for a start tag whose matching end tag follows later (children may come).
    pub has_children: bool,
}

impl Element {
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.get(key).map(String::as_str)
    }
}

/// What [`read_nodes`] hands on: an element (start or empty tag), or the end of one.
pub enum Node<'a> {
    Element(&'a Element),
    End(&'a str),
}

/// Reads `path` and calls `visit` with each element in document order.
pub fn read_elements(path: &Path, mut visit: impl FnMut(&Element)) -> Result<(), XmlError> {
    read_nodes(path, |node| {
        if let Node::Element(el) = node {
            visit(el)
        }
    })
}

/// Reads `path` and calls `visit` with each element and each closing tag in document order.
pub fn read_nodes(path: &Path, mut visit: impl FnMut(Node<'_>)) -> Result<(), XmlError> {
    let text = std::fs::read_to_string(path)
        .map_err(|source| XmlError::Read { path: path.to_owned(), source })?;
    let mut reader = Reader::from_str(&text);
    let malformed = |reader: &Reader<&[u8]>, message: String| XmlError::Malformed {
        path: path.to_owned(),
        offset: reader.error_position(),
        message,
    };
    loop {
        match reader.read_event() {
            Ok(Event::Start(tag)) => {
                visit(Node::Element(&element(&tag, true).map_err(|m| malformed(&reader, m))?))
            }
            Ok(Event::Empty(tag)) => {
                visit(Node::Element(&element(&tag, false).map_err(|m| malformed(&reader, m))?))
            }
            Ok(Event::End(tag)) => visit(Node::End(tag.name().as_ref())),
            Ok(Event::Eof) => return Ok(()),
            Ok(_) => {}
            Err(e) => return Err(malformed(&reader, e.to_string())),
        }
    }
}

fn element(tag: &BytesStart<'_>, has_children: bool) -> Result<Element, String> {
    let name = tag.name().as_ref().to_owned();
    let mut attrs = HashMap::new();
    for attr in tag.attributes() {
        let attr = attr.map_err(|e| e.to_string())?;
        let key = attr.key.as_ref().to_owned();
        let value = attr.normalized_value(XmlVersion::Implicit1_0).map_err(|e| e.to_string())?;
        attrs.insert(key, value.into_owned());
    }
    Ok(Element { name, attrs, has_children })
}
