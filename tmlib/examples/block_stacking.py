"""The enhanced block-stacking program of thesis Figure 5-5, in Python.

Visit three blocks, measure each with ``grip`` (Figure 5-6), sort them by size,
then stack them, largest at the bottom, on the place of the largest one;
finally go Home. As in the thesis, a STOP on the Teach Control ends it cleanly
(``Stopped``) and every reply is checked.

Run it on the simulated arm (it places the blocks itself), ten times faster
than real time::

    python -m tmlib.examples.block_stacking

or on a real Teachmover standing at Cal Pt-- with three blocks at ``PLACES``::

    python -m tmlib.examples.block_stacking /dev/ttyUSB0
"""

from __future__ import annotations

import sys

import numpy as np

from tmlib import Teachmover, cart_cmd
from tmlib.client import Stopped

PLACES = [(6.0, -4.0), (8.0, 0.0), (6.0, 4.0)]  #: where the blocks stand (x, y inches)
SIM_WIDTHS = [1.0, 1.5, 1.25]  #: the simulator's blocks (inches), one per place
SAFE_Z = 3.5  #: height the hand travels at, above any stack of these blocks (inches)
OPEN = 2.0  #: finger opening to approach a block with (inches)
SIM_PORT = "teachmover://sim?timescale=0.1&pen=0&pose=Cal+Pt--&seed=1"


def move_to(arm, x, y, z):
    """Move the hand to (x, y, z), pointing down, keeping the fingers as they are."""
    here = arm.cart_disp()
    arm.prel_cart([x - here[0], y - here[1], z - here[2], -90 - here[3], -here[4], 0])


def set_opening(arm, opening):
    """Open (or close) the fingers to ``opening`` inches where the hand is."""
    arm.prel_cart([0, 0, 0, 0, 0, opening - arm.cart_disp()[5]])


def pick(arm, x, y, height):
    """Grip the block standing at (x, y) whose top is at ``height``; returns its width."""
    move_to(arm, x, y, SAFE_Z)
    set_opening(arm, OPEN)
    move_to(arm, x, y, height / 2)  # fingers round the block's middle
    width = arm.grip()
    move_to(arm, x, y, SAFE_Z)
    return width


def place(arm, x, y, bottom):
    """Put the held block down with its bottom at ``bottom`` and let go."""
    width = arm.cart_disp()[5]
    move_to(arm, x, y, SAFE_Z)
    move_to(arm, x, y, bottom + width / 2 + 0.05)  # a hair above: it drops onto the stack
    set_opening(arm, OPEN)
    move_to(arm, x, y, SAFE_Z)


def stack_blocks(arm, places=PLACES, heights=None):
    """Measure the blocks at ``places`` and stack them on the largest; returns the widths.

    ``heights`` are the blocks' heights for reaching their middles (default: a
    cube's, measured by a first grip at 0.5 in).
    """
    arm.reset("Cal Pt--")  # zero the registers: the arm stands at Cal Pt--
    widths = []
    for k, (x, y) in enumerate(places):  # visit each block and measure it
        height = 1.0 if heights is None else heights[k]
        widths.append(pick(arm, x, y, height))
        place(arm, x, y, 0.0)  # put it back where it was
    print("measured widths (mm):", np.round(np.multiply(widths, 25.4), 1))

    order = np.argsort(widths)[::-1]  # descending
    base_x, base_y = places[order[0]]
    stack = np.cumsum(np.asarray(widths)[order])  # height of n blocks
    for n in range(1, len(order)):  # start stacking from the 2nd largest block
        k = order[n]
        if widths[k] * 25.4 <= 10:  # blocks exist and are > 10 mm
            break
        x, y = places[k]
        pick(arm, x, y, widths[k])
        place(arm, base_x, base_y, stack[n - 1])
    arm.pabs(cart_cmd([base_x, base_y, stack[-1] + 1, -90, 0, OPEN]))
    arm.pabs([0, 0, 0, 0, 0, 0])  # move to Home
    return widths


def main(argv=None):
    """Stack the blocks on the arm at ``argv[0]`` (default: the simulator)."""
    argv = sys.argv[1:] if argv is None else argv
    port = argv[0] if argv else SIM_PORT
    with Teachmover(port, pose="Cal Pt--", speed=230) as arm:
        if arm.blocks:  # the simulated table: put the blocks out (a real one has them)
            for width, (x, y) in zip(SIM_WIDTHS, PLACES, strict=True):
                arm.blocks.place(width, x, y)
        try:
            widths = stack_blocks(arm)
        except Stopped as e:
            print(f"stopped: {e}")
            return None
        if arm.blocks:
            for b in arm.blocks.all:
                print(f"block {b.width:.2f} in at ({b.x:.2f}, {b.y:.2f}), bottom {b.z:.2f} in")
        return widths


if __name__ == "__main__":
    main()
