// Every command of the registry (cli/registry.cpp): each maps its options onto the options struct of
// a workflow (workflows/) or study (studies/), calls its run function and prints the result.
#pragma once
#include <string>
#include <vector>

namespace ledvae {

#define LEDVAE_COMMAND(name) int name(const std::vector<std::string>& args, const std::string& command_line)
LEDVAE_COMMAND(demo_command);
LEDVAE_COMMAND(phantom_command);
LEDVAE_COMMAND(synth_command);
LEDVAE_COMMAND(sample_command);
LEDVAE_COMMAND(transfer_pca_command);
LEDVAE_COMMAND(prepare_command);
LEDVAE_COMMAND(train_command);
LEDVAE_COMMAND(encode_command);
LEDVAE_COMMAND(register_command);
LEDVAE_COMMAND(simulate_scan_command);
LEDVAE_COMMAND(generate_command);
LEDVAE_COMMAND(evaluate_command);
LEDVAE_COMMAND(render_command);
LEDVAE_COMMAND(edit_command);
LEDVAE_COMMAND(info_command);
LEDVAE_COMMAND(report_command);
LEDVAE_COMMAND(bench_command);
LEDVAE_COMMAND(eigenprojection_study_command);
LEDVAE_COMMAND(normality_study_command);
LEDVAE_COMMAND(signed_distance_study_command);
LEDVAE_COMMAND(locality_study_command);
LEDVAE_COMMAND(compare_study_command);
LEDVAE_COMMAND(associate_study_command);
LEDVAE_COMMAND(profile_study_command);
LEDVAE_COMMAND(normative_study_command);
LEDVAE_COMMAND(change_study_command);
LEDVAE_COMMAND(traversal_study_command);
LEDVAE_COMMAND(interpolate_study_command);
LEDVAE_COMMAND(swap_study_command);
LEDVAE_COMMAND(manipulate_study_command);
#undef LEDVAE_COMMAND

}  // namespace ledvae
