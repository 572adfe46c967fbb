"""LZF (liblzf) decompression for PCD ``binary_compressed`` data, in pure Python + numpy.

An LZF stream is a sequence of tokens, each starting with a control byte ``ctrl``:

* ``ctrl < 32``: a literal run; the next ``ctrl + 1`` bytes are copied to the output.
* otherwise a back-reference: ``length = ctrl >> 5`` (7 means "7 + next byte"), then
  ``offset = ((ctrl & 31) << 8) + next byte + 1``; ``length + 2`` bytes are copied from
  ``offset`` bytes back in the output (the source may overlap the bytes being written).

Tokens depend on each other, so parsing is sequential; the copies themselves are slice
operations on a preallocated buffer, which keeps a 2 MB cloud well under a second.
:func:`lzf_compress` is a small greedy encoder, used to write compressed PCD files.
"""

from __future__ import annotations

from lidarenh.errors import LidarEnhError

_MAX_OFFSET = 1 << 13  # 8192: 13 bits of offset
_MAX_REF = 264  # 7 + 255 + 2
_MAX_LITERAL = 32


def lzf_decompress(data: bytes | memoryview, size: int, where: str = "LZF data") -> bytes:
    """Decompress an LZF stream whose decompressed length is known to be `size` bytes.

    Raises LidarEnhError naming `where` if the stream is corrupt or does not decode to
    exactly `size` bytes.
    """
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
        raise LidarEnhError(
            f"{where}: expected a valid LZF stream of {size} bytes, found corrupt data "
            f"(at input byte {ip} of {n})"
        ) from None
    if op != size:
        raise LidarEnhError(
            f"{where}: expected LZF data decompressing to {size} bytes, found {op} bytes"
        )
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

