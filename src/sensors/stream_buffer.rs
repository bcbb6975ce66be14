//! The byte buffer behind the push-based binary framers (UBX, Xbus): bytes pushed at the back,
//! frames and garbage consumed from the front, every byte passed over without a frame counted.

/// Holds at most one pushed chunk plus one partial frame: consumed bytes are dropped on the
/// next push, so the buffer never grows with the stream.
#[derive(Debug, Default)]
pub struct StreamBuffer {
    buf: Vec<u8>,
    /// Bytes of `buf` already consumed.
    start: usize,
    /// Stream offset of `buf[0]`.
    base_offset: u64,
    /// Bytes passed over without a frame: garbage, resynchronisation, leftovers at the end.
    skipped: u64,
}

impl StreamBuffer {
    /// Appends bytes, first dropping what was consumed.
    pub fn push(&mut self, bytes: &[u8]) {
        if self.start > 0 {
            self.buf.drain(..self.start);
            self.base_offset += self.start as u64;
            self.start = 0;
        }
        self.buf.extend_from_slice(bytes);
    }

    /// The bytes not consumed yet.
    pub fn rest(&self) -> &[u8] {
        self.buf.get(self.start..).unwrap_or_default()
    }

    /// Stream offset of the first byte of [`Self::rest`].
    pub fn offset(&self) -> u64 {
        self.base_offset + self.start as u64
    }

    /// Passes over `n` bytes that belong to no frame.
    pub fn skip(&mut self, n: usize) {
        let n = n.min(self.buffered());
        self.start += n;
        self.skipped += n as u64;
    }

    /// Consumes `n` bytes handed out as a frame.
    pub fn consume(&mut self, n: usize) {
        self.start += n.min(self.buffered());
    }

    /// End of stream: whatever is left counts as skipped.
    pub fn finish(&mut self) {
        self.skip(self.buffered());
    }

    /// Bytes held and not yet consumed.
    pub fn buffered(&self) -> usize {
        self.buf.len().saturating_sub(self.start)
    }

    /// Bytes passed over so far.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_skips_and_consumption_add_up_across_pushes() {
        let mut b = StreamBuffer::default();
        b.push(b"xxFRAME");
        b.skip(2);
        assert_eq!((b.rest(), b.offset()), (&b"FRAME"[..], 2));
        b.consume(5);
        b.push(b"yyy");
        assert_eq!((b.rest(), b.offset(), b.buffered()), (&b"yyy"[..], 7, 3));
        b.finish();
        assert_eq!((b.skipped(), b.buffered(), b.offset()), (5, 0, 10));
        // Over-long skips and consumes stop at the end of what is held.
        b.push(b"z");
        b.skip(9);
        b.consume(9);
        assert_eq!((b.skipped(), b.offset()), (6, 11));
    }
}
