"""``ros2 bag info``: a bag's summary in rosbag2's text layout.

For a complete bag the layout is rosbag2's (Files, Bag size, Storage id, ROS
Distro, Duration, Start, End, Messages, Topic information, Service). For a bag
that was cut short (no metadata.yaml, no MCAP summary, a truncated or corrupt
record) it still prints what it could count from the intact chunks and adds a
``Status:`` line saying the recording was cut short and why.
"""
from __future__ import annotations

import datetime as _dt
from pathlib import Path
from typing import List

from .reader import BagReader

_LABEL_WIDTH = 19  # "Topic information: " and the other labels are padded to this


def format_file_size(size_bytes: int) -> str:
    """rosbag2's size text (rosbag2_py ``format_file_size``): divide by 1024 while >= 1024,
    then fixed-point with 0 decimals for bytes, 1 otherwise (``512 B``, ``2.0 MiB``)."""
    units = ["B", "KiB", "MiB", "GiB", "TiB"]
    size, index = float(max(size_bytes, 0)), 0
    while size >= 1024 and index < len(units) - 1:
        size /= 1024
        index += 1
    return f"{size:.{0 if index == 0 else 1}f} {units[index]}"


def format_duration(ns: int) -> str:
    return f"{ns // 1_000_000_000}.{ns % 1_000_000_000:09d}"


def format_time_point(ns: int) -> str:
    """``Jun 11 2024 10:22:23.613376378 (1718094143.613376378)`` in local time."""
    sec, frac = divmod(int(ns), 1_000_000_000)
    local = _dt.datetime.fromtimestamp(sec)
    return f"{local:%b} {local.day:2d} {local:%Y %H:%M:%S}.{frac:09d} ({sec}.{frac:09d})"


def _label(name: str) -> str:
    return (name + ":").ljust(_LABEL_WIDTH)


def format_info(reader: BagReader) -> str:
    meta = reader.metadata or {}
    files = [f.name for f in reader.files]
    # rosbag2 counts the data files only (metadata.yaml is not part of the bag size)
    size = sum(Path(f).stat().st_size for f in reader.files)
    start, end = reader.start_ns, reader.end_ns
    lines: List[str] = [""]             # rosbag2 starts the text with a blank line
    lines.append(_label("Files") + ("\n" + " " * _LABEL_WIDTH).join(files))
    lines.append(_label("Bag size") + format_file_size(size))
    lines.append(_label("Storage id") + str(meta.get("storage_identifier", "mcap")))
    lines.append(_label("ROS Distro") + str(meta.get("ros_distro", "unknown")))
    lines.append(_label("Duration") + format_duration(max(0, end - start)) + "s")
    lines.append(_label("Start") + format_time_point(start))
    lines.append(_label("End") + format_time_point(end))
    lines.append(_label("Messages") + str(reader.message_count))
    topics = list(reader.topics.values())
    topic_lines = [f"Topic: {t.name} | Type: {t.type} | Count: {t.count} | "
                   f"Serialization Format: {t.serialization_format}" for t in topics]
    lines.append("Topic information: " + ("\n" + " " * _LABEL_WIDTH).join(topic_lines))
    lines.append(_label("Service") + "0")
    lines.append("Service information: ")
    if not reader.complete:
        lines.append(_label("Status") + "cut short (no summary / metadata incomplete): "
                     + "; ".join(reader.problems))
    return "\n".join(lines)


def bag_info(path) -> str:
    """The ``ros2 bag info`` text of the bag at ``path`` (BagError if unreadable)."""
    return format_info(BagReader(path, partial_ok=True))
