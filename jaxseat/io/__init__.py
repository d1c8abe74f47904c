"""Configuration schema and loading, labeled results, measured-data files."""

from ._biodynamic_data import BIODYNAMIC_QUANTITIES as BIODYNAMIC_QUANTITIES
from ._biodynamic_data import biodynamic_csv_comments as biodynamic_csv_comments
from ._biodynamic_data import read_biodynamic_csv as read_biodynamic_csv
from ._biodynamic_data import read_biodynamic_data as read_biodynamic_data
from ._biodynamic_data import read_uff58 as read_uff58
from ._biodynamic_data import reference_data_path as reference_data_path
from ._biodynamic_data import validate_biodynamic_table as validate_biodynamic_table
from ._biodynamic_data import write_biodynamic_csv as write_biodynamic_csv
from ._biodynamic_data import write_uff58 as write_uff58
from ._config import GENERIC_SECTIONS as GENERIC_SECTIONS
from ._config import ConfigError as ConfigError
from ._config import Key as Key
from ._config import ModelSection as ModelSection
from ._config import RunSpec as RunSpec
from ._config import analysis_kind as analysis_kind
from ._config import assemble_spec as assemble_spec
from ._config import parse_freqs as parse_freqs
from ._cyclic_data import CyclicDataError as CyclicDataError
from ._cyclic_data import read_cyclic_csv as read_cyclic_csv
from ._cyclic_data import write_cyclic_csv as write_cyclic_csv
from ._cyclic_data import write_foam_toml as write_foam_toml
from ._frf_data import read_frf_csv as read_frf_csv
from ._frf_data import read_frf_data as read_frf_data
from ._frf_data import table_from_dataset as table_from_dataset
from ._frf_data import validate_table as validate_table
from ._frf_data import write_frf_csv as write_frf_csv
from ._results import ChunkStore as ChunkStore
from ._results import coords_for as coords_for
from ._results import grid_points as grid_points
from ._results import to_netcdf as to_netcdf
from ._results import unflatten as unflatten
from ._results import variable as variable
from ._schema import Group as Group
from ._schema import Table as Table
from ._schema import check_keys as check_keys
from ._schema import group_values as group_values
from ._schema import nonneg as nonneg
from ._schema import positive as positive
from ._schema import schema_rows as schema_rows
from ._schema import section as section
from ._schema import suggest as suggest
from ._schema import table_values as table_values
from ._schema import validate_value as validate_value
from ._signal_data import read_psd_csv as read_psd_csv
from ._signal_data import read_signal_csv as read_signal_csv
from ._signal_data import resample as resample
from ._signal_data import write_signal_csv as write_signal_csv

__all__ = [
    "read_biodynamic_data",
    "read_uff58",
    "reference_data_path",
    "write_biodynamic_csv",
    "write_uff58",
    "Key",
    "read_cyclic_csv",
    "write_cyclic_csv",
    "write_foam_toml",
    "read_frf_data",
    "table_from_dataset",
    "write_frf_csv",
    "to_netcdf",
    "read_psd_csv",
    "read_signal_csv",
    "write_signal_csv",
]
