"""Readers: one module (or package) per raw format, registered by name (`base.register_reader`); each turns a raw
root into a `DatasetSpec` of sequences whose frames the transforms then convert."""
