"""`./scripts/analyze trim`: steady-glide trim (wires_plant.trim) as JSON."""
import math

from wires_plant.aero_database import AeroDatabase
from wires_plant.atmosphere import us1976
from wires_plant.trim import chapter4_environment, chapter4_trim, sixdof_trim
from wires_plant.vehicle import VehicleParameters


def register(subparsers):
    """Add the `trim` sub-command."""
    from wires_control.analysis.cli import add_common_options
    parser = subparsers.add_parser("trim", help="steady straight glide at a given angle of attack")
    parser.add_argument("--alpha-deg", type=float, required=True, help="angle of attack [deg]")
    parser.add_argument("--altitude-m", type=float, default=5000.0, help="geometric altitude [m]")
    parser.add_argument("--model", choices=("chapter4", "sixdof"), default="chapter4",
                        help="chapter4: thesis (4.4-3..4.4-6) with table 4.4-4; sixdof: all balances, "
                             "full database, US76 atmosphere")
    parser.add_argument("--density-kgm3", type=float,
                        help="chapter4 only: air density (default: table 4.4-3's 0.736 at its 5000 m, "
                             "else the US76 density at --altitude-m)")
    parser.add_argument("--vehicle-file", help="sixdof only: vehicle YAML (default WIRES#015)")
    parser.add_argument("--aero-database-dir", help="sixdof only: aero CSV directory (default WIRES#015)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def run(args):
    alpha = math.radians(args.alpha_deg)
    if args.model == "chapter4":
        table_altitude, _, _ = chapter4_environment()
        density = args.density_kgm3
        if density is None and args.altitude_m != table_altitude:
            density = us1976(args.altitude_m).density_kgm3
        return chapter4_trim(alpha, density_kgm3=density, altitude_m=args.altitude_m).as_dict()
    vehicle = VehicleParameters.load(args.vehicle_file)
    db = AeroDatabase.load(args.aero_database_dir)
    return sixdof_trim(alpha, args.altitude_m, vehicle, db).as_dict()
