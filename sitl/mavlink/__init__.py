"""The MAVLink vehicle: the only part of ``sitl`` that uses pymavlink.

Endpoints and links (``endpoints``, ``link``), stream scheduling (``streams``), the inbound
boundary (``decode``, ``dispatch``, ``commands``), the outbound one (``snapshot``,
``encoders``, ``targets``, ``statustext``), parameters (``parameters``, ``paramdefs``), the
mission protocol (``mission_items``, ``mission_protocol``, ``mission_transfer``), scripted
input (``script``), and ``vehicle.MavlinkVehicle``, which puts them around one
``sitl.core.Simulation``. Every MAVLink unit and sign conversion lives here.
"""
