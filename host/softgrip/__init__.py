"""softgrip: firmware and host toolkit for pneumatic soft grippers."""
__version__ = "0.2.0"
