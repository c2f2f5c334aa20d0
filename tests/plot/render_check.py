#!/usr/bin/env python3
"""usage: render_check.py PROGD DATA.csv WORKDIR

Predicts case 2 of DATA with the kinematic baseline, plots it with `progd plot`, renders the SVG with a real
SVG renderer (librsvg's rsvg-convert, installed by ./dev) and checks the rendered pixels against what the SVG
says it draws:
  - the PNG has the figure's pixel size;
  - inside every vehicle box (grey #9e9e9e at fill-opacity 0.85) most pixels are that grey blended over white;
  - the centre of every prediction endpoint ('x') has ink, and that of the last one drawn (on top of every
    other shape) is dominated by its mode's colour.
A missing renderer is a failure, not a skip.
"""
import shutil
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
import zlib
from pathlib import Path

SVG = "{http://www.w3.org/2000/svg}"


def fail(message):
    print("FAIL: " + message)
    sys.exit(1)


def decode_png(data):
    """RGBA rows of an 8-bit, non-interlaced RGB or RGBA PNG (what rsvg-convert writes)."""
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        fail("the renderer did not write a PNG")
    pos, idat, header = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    width, height, depth, color, _, _, interlace = header
    if depth != 8 or color not in (2, 6) or interlace != 0:
        fail(f"unexpected PNG layout (bit depth {depth}, colour type {color}, interlace {interlace})")
    channels = 4 if color == 6 else 3
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            left = line[i - channels] if i >= channels else 0
            up = previous[i]
            corner = previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + left) & 255
            elif kind == 2:
                line[i] = (line[i] + up) & 255
            elif kind == 3:
                line[i] = (line[i] + (left + up) // 2) & 255
            elif kind == 4:
                p = left + up - corner
                pa, pb, pc = abs(p - left), abs(p - up), abs(p - corner)
                line[i] = (line[i] + (left if pa <= pb and pa <= pc else up if pb <= pc else corner)) & 255
        rows.append(line)
        previous = line
    pixel = lambda x, y: tuple(rows[y][x * channels:x * channels + 3])
    return width, height, pixel


def path_points(d):
    """The vertices of an 'M x y L x y ... [Z]' path."""
    numbers = [float(t) for t in d.replace("M", " ").replace("L", " ").replace("Z", " ").split()]
    return list(zip(numbers[0::2], numbers[1::2]))


def inside(polygon, x, y):
    hit = False
    for (x0, y0), (x1, y1) in zip(polygon, polygon[1:] + polygon[:1]):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            hit = not hit
    return hit


def hex_rgb(color):
    return tuple(int(color[i:i + 2], 16) for i in (1, 3, 5))


def main():
    progd, data, work = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    renderer = shutil.which("rsvg-convert")
    if renderer is None:
        fail("rsvg-convert not found (Debian package librsvg2-bin; ./dev installs it)")
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    subprocess.run([progd, "predict", "--model", "kinematic", "--data", data, "--out", str(work)], check=True)
    svg = work / "fig.svg"
    subprocess.run([progd, "plot", "--data", data, "--case", "2", "--pred", str(work / "TestMerge_sub.csv"),
                    "--out", str(svg)], check=True)
    png = work / "fig.png"
    subprocess.run([renderer, "--format=png", "--output", str(png), str(svg)], check=True)

    root = ET.parse(svg).getroot()
    width, height, pixel = decode_png(png.read_bytes())
    if (width, height) != (round(float(root.get("width"))), round(float(root.get("height")))):
        fail(f"PNG is {width}x{height}, the SVG is {root.get('width')}x{root.get('height')}")

    elements = list(root.iter())
    boxes = [e for e in elements if e.tag == SVG + "path" and e.get("class") == "agent-box"]
    if not boxes:
        fail("the figure draws no agent box")
    grey = hex_rgb(boxes[0].get("fill"))
    opacity = float(boxes[0].get("fill-opacity"))
    over_white = tuple(round(opacity * c + (1 - opacity) * 255) for c in grey)
    checked_boxes = 0
    for box in boxes:
        polygon = path_points(box.get("d"))
        xs, ys = [p[0] for p in polygon], [p[1] for p in polygon]
        interior = [(x, y) for x in range(int(min(xs)), int(max(xs)) + 1) for y in range(int(min(ys)), int(max(ys)) + 1)
                    if all(inside(polygon, x + 0.5 + dx, y + 0.5 + dy) for dx in (-1.5, 1.5) for dy in (-1.5, 1.5))
                    and 0 <= x < width and 0 <= y < height]
        if len(interior) < 50:
            continue  # a pedestrian's box: too small for the lines drawn across it to leave most of it grey
        matching = sum(1 for x, y in interior if max(abs(a - b) for a, b in zip(pixel(x, y), over_white)) <= 3)
        # Lines drawn later (lane bounds, the history, predictions) may cross a box, but not most of it.
        if matching < 0.5 * len(interior):
            fail(f"agent box {box.get('d')}: {matching} of {len(interior)} interior pixels are {over_white}")
        checked_boxes += 1
    if checked_boxes == 0:
        fail("no vehicle box large enough to check")
    print(f"{checked_boxes} vehicle boxes rendered as {over_white}")

    legends = [e for e in elements if e.tag == SVG + "rect" and e.get("class") == "legend"]
    def under_legend(x, y):
        return any(float(r.get("x")) - 8 <= x <= float(r.get("x")) + float(r.get("width")) + 8 and
                   float(r.get("y")) - 8 <= y <= float(r.get("y")) + float(r.get("height")) + 8 for r in legends)
    endpoints = [e for e in elements if e.tag == SVG + "path" and (e.get("class") or "").startswith("endpoint")]
    def centre(cross):
        (x0, y0), (x1, y1) = path_points(cross.get("d"))[:2]
        return (x0 + x1) / 2, (y0 + y1) / 2
    visible = [c for c in endpoints if not under_legend(*centre(c)) and 0 <= centre(c)[0] < width and
               0 <= centre(c)[1] < height]
    if not visible:
        fail("no prediction endpoint to check (the figure draws none outside the legend)")
    for cross in visible:  # every 'x' leaves ink at its centre (a later mode's line may cross it)
        x, y = centre(cross)
        if min(pixel(int(x), int(y))) > 200:
            fail(f"endpoint at ({x:.1f}, {y:.1f}): pixel {pixel(int(x), int(y))} is blank")
    # The last 'x' drawn is on top of every shape: its centre pixel must be mostly its mode's colour.
    x, y = centre(visible[-1])
    color, got = hex_rgb(visible[-1].get("stroke")), pixel(int(x), int(y))
    toward = [(255 - g) / (255 - c) for g, c in zip(got, color) if c < 200]  # 1 = exactly the colour
    if not toward or min(toward) < 0.5 or max(abs(g - c) for g, c in zip(got, color) if c < 200) > 0.5 * 255:
        fail(f"last endpoint at ({x:.1f}, {y:.1f}): pixel {got}, expected mostly {color}")
    checked = len(visible)
    print(f"{checked} prediction endpoints have ink, the last one drawn is {got} (mode colour {color})")


if __name__ == "__main__":
    main()
