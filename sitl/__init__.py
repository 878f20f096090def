"""remus-sitl: a MAVLink-speaking software-in-the-loop simulator of the REMUS 100 AUV."""

__version__ = "0.1.0"
