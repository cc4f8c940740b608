#pragma once
/// @file commands.h
/// The subcommands of the `nonholo` executable (`serve` is that of `nonholo-serve`). Each returns
/// the process exit status.

namespace nonholo {

/// `nonholo simulate FILE [--controller NAME] [--csv OUT] [--json]`: headless run of a scenario.
int RunSimulateCommand(int argc, char** argv);

/// `nonholo serve [--host H] [--port P] [--db FILE] [--workers N] [--web DIR] ...`: the service.
int RunServeCommand(int argc, char** argv);

/// `nonholo study FILE [--shard K/N] [--out FILE.db] [--csv FILE] [--threads T]`: headless study.
int RunStudyCommand(int argc, char** argv);

/// `nonholo import FILE.db... [--db DB] [--study ID]`: merges study databases.
int RunImportCommand(int argc, char** argv);

/// `nonholo plant list|check FILE [--plants DIR] [--json]`: the plant descriptions.
int RunPlantCommand(int argc, char** argv);

}  // namespace nonholo
