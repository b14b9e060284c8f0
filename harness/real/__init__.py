"""The real SDH2: clients of its two controllers, the ``real`` backend, and an emulator of both.

=====================  ==========================================================================
``ascii``              the joint controller's ASCII lines: format, parse, rebuild from a byte stream
``links``              byte links: CAN via python-can (ids 42/43), RS232/TCP via pyserial URLs
``sdh``                ``SDHClient``: connect, axes, moves, power, the emergency stop
``dsa_packets``        DSACON32m framing and CRC16; ``PacketReader`` resynchronises on a stream
``dsa_payloads``       info replies and tactile frames (RLE), both ways
``pad_order``          the one place the wire's (unconfirmed) row order is decided
``dsa``                ``DSAClient``: start-up quirks, single frames, streaming, draining
``config``             ``Connection``: the connection options, from flags and a config file
``backend``            ``RealHand``: ``Hand`` on the two clients (registered as ``real``)
``faults``             fault injection for the emulator
``emu_sdh``, ``emu_dsa``  the controllers' side of each protocol, played by a ``SimHand``
``emu_net``, ``emulator``  the emulator's CAN and TCP servers; ``Emulator``
``commands``           ``harness hand ...`` and ``harness emulate``
=====================  ==========================================================================

python-can and pyserial are imported only inside functions, PyBullet only by the emulator.
"""
