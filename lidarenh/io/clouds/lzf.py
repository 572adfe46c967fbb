"""LZF (liblzf) decompression for PCD ``binary_compressed`` data, in pure Python + numpy.

An LZF stream is a sequence of tokens, each starting with a control byte ``ctrl``:

* ``ctrl < 32``: a literal run; the next ``ctrl + 1`` bytes are copied to the output.
* otherwise a back-reference: ``length = ctrl >> 5`` (7 means "7 + next byte"), then
  ``offset = ((ctrl & 31) << 8) + next byte + 1``; ``length + 2`` bytes are copied from
  ``offset`` bytes back in the output (the source may overlap the bytes being written).

:func:`lzf_decompress_vectorised` decodes without a Python loop over tokens, in numpy:

1. every byte position gets the position of the token that would follow a token starting
   there; the token starts are the chain of these "next" pointers from byte 0, found by
   pointer doubling (log2(tokens) rounds of gathers);
2. each output byte is either a literal (an input byte) or a copy of an EARLIER output byte;
   the copy chains (overlapping references make long ones) are collapsed by pointer jumping
   until every output byte points at a literal.

:func:`lzf_decompress` uses it for large, poorly compressible streams (lidar floats of 1 MB
and more); streams that compress well have few tokens but deep copy chains, and small ones
little to gain, so those go through the sequential decoder.

:func:`lzf_decompress_reference` is the plain sequential decoder (the test oracle and the
benchmark baseline, eval/bench_lzf.py); :func:`lzf_compress` a small greedy encoder, used to
write compressed PCD files.
"""

from __future__ import annotations

import numpy as np

from lidarenh.errors import LidarEnhError

_MAX_OFFSET = 1 << 13  # 8192: 13 bits of offset
_MAX_REF = 264  # 7 + 255 + 2
_MAX_LITERAL = 32
# Below this output size, or for streams compressed to under half, the sequential decoder is
# as fast or faster (eval/bench_lzf.py).
_VECTOR_MIN_SIZE = 1 << 20


def lzf_decompress(data: bytes | memoryview, size: int, where: str = "LZF data") -> bytes:
    """Decompress an LZF stream whose decompressed length is known to be `size` bytes.

    Raises LidarEnhError naming `where` if the stream is corrupt or does not decode to
    exactly `size` bytes.
    """
    if size < _VECTOR_MIN_SIZE or 2 * len(data) < size:
        return lzf_decompress_reference(data, size, where)
    return lzf_decompress_vectorised(data, size, where)


def lzf_decompress_vectorised(data: bytes | memoryview, size: int,
                              where: str = "LZF data") -> bytes:
    """The numpy decoder of the module docstring (same contract as :func:`lzf_decompress`)."""
    src = np.frombuffer(bytes(data), dtype=np.uint8)
    n = len(src)
    if n == 0 or size == 0:
        if n == size == 0:
            return b""
        raise _corrupt(where, size, f"{n} input bytes for {size} output bytes")
    c = np.concatenate([src, np.zeros(2, np.uint8)]).astype(np.int64)  # safe look-ahead
    ctrl, nxt1 = c[:n], c[1 : n + 1]
    literal = ctrl < 32
    long_ref = (ctrl >> 5) == 7
    consumed = np.where(literal, ctrl + 2, np.where(long_ref, 3, 2))
    produced = np.where(literal, ctrl + 1, np.where(long_ref, nxt1 + 9, (ctrl >> 5) + 2))
    starts = _chain_from_zero(np.minimum(np.arange(n) + consumed, n), n)
    ends = starts + consumed[starts]
    if ends[-1] != n:
        raise _corrupt(where, size, f"a token running past the end of the {n} input bytes")
    lengths = produced[starts]
    out_start = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    if out_start[-1] + lengths[-1] != size:
        raise _corrupt(where, size, f"{int(out_start[-1] + lengths[-1])} bytes")
    # Every output byte copies an input byte (literal tokens) or an earlier output byte
    # (references); int32 indices halve the memory traffic of the gathers below.
    lit_tok = literal[starts]
    token = np.repeat(np.arange(len(starts), dtype=np.int32), lengths)  # (size,)
    is_lit = lit_tok[token]
    # literal byte p comes from input byte p - out_start + start + 1 of its token
    shift = (starts + 1 - out_start).astype(np.int64)
    # a reference byte p copies output byte p - offset
    offset_byte = np.where(long_ref[starts], c[np.minimum(starts + 2, n)], nxt1[starts])
    offset = ((ctrl[starts] & 0x1F) << 8) + offset_byte + 1
    position = np.arange(size, dtype=np.int64)
    parent = np.where(is_lit, position, position - offset[token]).astype(np.int32)
    if parent.min() < 0:
        raise _corrupt(where, size, "a reference before the start of the output")
    value = np.zeros(size, np.uint8)
    value[is_lit] = src[(position + shift[token])[is_lit]]
    # Collapse copy chains by pointer jumping, only over bytes not yet pointing at a literal.
    active = np.flatnonzero(~is_lit[parent])
    while active.size:
        parent[active] = parent[parent[active]]
        active = active[~is_lit[parent[active]]]
    return value[parent].tobytes()


def _chain_from_zero(nxt: np.ndarray, n: int) -> np.ndarray:
    """Sorted positions 0, nxt[0], nxt[nxt[0]], ... below n (pointer doubling)."""
    jump = np.concatenate([nxt, [n]])  # position n is the end: it jumps to itself
    on_chain = np.zeros(n + 1, dtype=bool)
    on_chain[0] = True
    while jump[0] < n:
        # on_chain holds the first 2^k chain positions, jump is next applied 2^k times
        on_chain[jump[on_chain]] = True
        jump = jump[jump]
    return np.flatnonzero(on_chain[:n])


def _corrupt(where: str, size: int, found: str) -> LidarEnhError:
    return LidarEnhError(f"{where}: expected a valid LZF stream of {size} bytes, found {found}")


def lzf_decompress_reference(data: bytes | memoryview, size: int,
                             where: str = "LZF data") -> bytes:
    """The sequential decoder, one token at a time (same contract as :func:`lzf_decompress`)."""
    src = bytes(data)
    out = bytearray(size)
    ip, op, n = 0, 0, len(src)
    try:
        while ip < n:
            ctrl = src[ip]
            ip += 1
            if ctrl < 32:
                run = ctrl + 1
                if ip + run > n or op + run > size:
                    raise IndexError
                out[op : op + run] = src[ip : ip + run]
                ip += run
                op += run
                continue
            length = ctrl >> 5
            if length == 7:
                length += src[ip]
                ip += 1
            length += 2
            ref = op - ((ctrl & 0x1F) << 8) - src[ip] - 1
            ip += 1
            if ref < 0 or op + length > size:
                raise IndexError
            offset = op - ref
            if offset >= length:
                out[op : op + length] = out[ref : ref + length]
            else:
                # Overlapping copy repeats the last `offset` bytes: copy in offset-sized chunks.
                for start in range(0, length, offset):
                    chunk = min(offset, length - start)
                    out[op + start : op + start + chunk] = out[ref + start : ref + start + chunk]
            op += length
    except IndexError:
        raise _corrupt(where, size, f"corrupt data at input byte {ip} of {n}") from None
    if op != size:
        raise _corrupt(where, size, f"{op} bytes")
    return bytes(out)


def lzf_compress(data: bytes) -> bytes:
    """Compress `data` into an LZF stream that :func:`lzf_decompress` (and liblzf) reads.

    Greedy matching on a 3-byte hash table, like liblzf's fast mode; not tuned for ratio.
    """
    src = bytes(data)
    n = len(src)
    out = bytearray()
    literal = bytearray()
    table: dict[bytes, int] = {}

    def flush() -> None:
        for start in range(0, len(literal), _MAX_LITERAL):
            chunk = literal[start : start + _MAX_LITERAL]
            out.append(len(chunk) - 1)
            out.extend(chunk)
        literal.clear()

    ip = 0
    while ip < n:
        key = src[ip : ip + 3]
        ref = table.get(key) if len(key) == 3 else None
        table[key] = ip
        if ref is not None and ip - ref <= _MAX_OFFSET:
            length = 3
            while ip + length < n and length < _MAX_REF and src[ref + length] == src[ip + length]:
                length += 1
            flush()
            off = ip - ref - 1
            code = length - 2
            if code < 7:
                out.append((code << 5) | (off >> 8))
            else:
                out.append((7 << 5) | (off >> 8))
                out.append(code - 7)
            out.append(off & 0xFF)
            ip += length
            continue
        literal.append(src[ip])
        ip += 1
    flush()
    return bytes(out)

