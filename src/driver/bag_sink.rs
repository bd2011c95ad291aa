//! A [`Sink`] that writes the inputs and outputs into an MCAP file, as `hodyn replay` does:
//! inputs on their own topic as they were, outputs on `/<topic>` (namespace `/`), each output
//! topic declared when its first message is written.

use std::io::{Seek, Write};

use super::Sink;
use crate::bag::schema::channel_metadata_for;
use crate::bag::{BagError, QosProfile, ThreadedBagWriter};
use crate::pipeline::{OutputKind, OutputQos};

/// Writes to a [`ThreadedBagWriter`]; the first write error stops writing and is kept for
/// [`take_error`](Self::take_error).
pub struct BagSink<W: Write + Seek + Send + 'static> {
    writer: ThreadedBagWriter<W>,
    /// The topic of the inputs that follow (declared by the caller).
    input_topic: String,
    /// The writer's number of `input_topic`, looked up at its first input.
    input_number: Option<usize>,
    /// The writer's number of each output kind's topic, once declared.
    output_numbers: [Option<usize>; OutputKind::ALL.len()],
    error: Option<BagError>,
}

/// The recording QoS of an output kind.
pub fn bag_qos(qos: OutputQos) -> QosProfile {
    match qos {
        OutputQos::Reliable => QosProfile::RELIABLE,
    }
}

impl<W: Write + Seek + Send + 'static> BagSink<W> {
    pub fn new(writer: ThreadedBagWriter<W>) -> Self {
        Self {
            writer,
            input_topic: String::new(),
            input_number: None,
            output_numbers: [None; OutputKind::ALL.len()],
            error: None,
        }
    }

    /// The writer, to declare input topics.
    pub fn writer(&mut self) -> &mut ThreadedBagWriter<W> {
        &mut self.writer
    }

    /// The topic the next inputs are written on (declared on the writer already).
    pub fn set_input_topic(&mut self, topic: &str) {
        if self.input_topic != topic {
            self.input_topic.clear();
            self.input_topic.push_str(topic);
            self.input_number = None;
        }
    }

    /// The first write error so far, if any.
    pub fn take_error(&mut self) -> Result<(), BagError> {
        self.error.take().map_or(Ok(()), Err)
    }

    /// Finishes the file (or returns the first write error).
    pub fn finish(mut self) -> Result<W, BagError> {
        self.take_error()?;
        self.writer.finish()
    }

    fn keep(&mut self, result: Result<(), BagError>) {
        if let Err(error) = result
            && self.error.is_none()
        {
            self.error = Some(error);
        }
    }

    /// Adds the output kind's topic; returns the writer's number of it.
    fn declare(&mut self, kind: OutputKind) -> Result<usize, BagError> {
        let spec = kind.spec();
        let topic = kind.recorded_topic();
        self.writer.add_topic_raw(
            topic,
            spec.type_info.type_name,
            spec.type_info.schema_text,
            &channel_metadata_for(spec.type_info.type_hash, &bag_qos(spec.qos)),
        )?;
        let number = self
            .writer
            .topic_number(topic)
            .ok_or_else(|| BagError::UnknownTopic(topic.to_string()))?;
        self.output_numbers[kind.index()] = Some(number);
        Ok(number)
    }
}

impl<W: Write + Seek + Send + 'static> Sink for BagSink<W> {
    fn wants_input(&self) -> bool {
        true
    }

    fn input(&mut self, cdr: &[u8], log_time_ns: u64) {
        if self.error.is_some() {
            return;
        }
        // (The name is looked up once per input topic, not per message.)
        let number = match self.input_number {
            Some(number) => number,
            None => match self.writer.topic_number(&self.input_topic) {
                Some(number) => {
                    self.input_number = Some(number);
                    number
                }
                None => {
                    let unknown = BagError::UnknownTopic(self.input_topic.clone());
                    return self.keep(Err(unknown));
                }
            },
        };
        let result = self.writer.write_cdr_numbered(number, cdr, log_time_ns);
        self.keep(result);
    }

    fn output(&mut self, kind: OutputKind, _stamp_ns: i64, log_time_ns: u64, cdr: &mut Vec<u8>) {
        if self.error.is_some() {
            return;
        }
        let number = match self.output_numbers[kind.index()] {
            Some(number) => number,
            None => match self.declare(kind) {
                Ok(number) => number,
                Err(error) => return self.keep(Err(error)),
            },
        };
        let result = self.writer.write_cdr_numbered(number, cdr, log_time_ns);
        self.keep(result);
    }
}
