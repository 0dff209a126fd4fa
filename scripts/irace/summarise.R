# Summarises an irace run (irace.Rdata) in the shape of `pfsm design`'s output, to compare them:
#   Rscript summarise.R irace.Rdata OUT_DIR
# writes OUT_DIR/elites.txt (final elites as AutoMoDe strings, best first),
# OUT_DIR/iterations.jsonl (per iteration: candidates raced, new ones, runs, instances, elites,
# soft restart) and OUT_DIR/candidates.csv (every configuration: id, parent, iteration, runs,
# mean score, machine).
suppressMessages(library(irace))
args <- commandArgs(trailingOnly = TRUE)
if (length(args) != 2) stop("usage: Rscript summarise.R irace.Rdata OUT_DIR")
load(args[1])
out <- args[2]
r <- iraceResults
params <- r$parameters
confs <- r$allConfigurations
machine <- function(id) {
  row <- confs[confs$.ID. == id, unlist(params$names), drop = FALSE]
  trimws(buildCommandLine(unlist(row), unlist(params$switches)))
}
elites <- r$allElites[[length(r$allElites)]]
writeLines(vapply(elites, machine, ""), file.path(out, "elites.txt"))
log <- as.data.frame(r$experimentLog)
first_seen <- tapply(log$iteration, log$configuration, min)
lines <- character(0)
for (it in sort(unique(log$iteration))) {
  rows <- log[log$iteration == it, ]
  raced <- unique(rows$configuration)
  new <- raced[first_seen[as.character(raced)] == it]
  el <- r$allElites[[it]]
  exps <- r$experiments
  means <- vapply(el, function(e) mean(exps[, as.character(e)], na.rm = TRUE), 0)
  sr <- if (!is.null(r$softRestart) && length(r$softRestart) >= it) isTRUE(r$softRestart[it]) else FALSE
  lines <- c(lines, sprintf(
    '{"iteration":%d,"candidates":%d,"new_candidates":%d,"evaluations":%d,"instances":%d,"soft_restart":%s,"elites":[%s],"mean_scores":[%s]}',
    it, length(raced), length(new), nrow(rows), length(unique(rows$instance)),
    tolower(as.character(sr)), paste(el, collapse = ","),
    paste(sprintf("%.3f", -means), collapse = ",")))
}
writeLines(lines, file.path(out, "iterations.jsonl"))
exps <- r$experiments
ids <- confs$.ID.
runs <- vapply(ids, function(i) sum(!is.na(exps[, as.character(i)])), 0L)
mean_score <- vapply(ids, function(i) -mean(exps[, as.character(i)], na.rm = TRUE), 0)
df <- data.frame(candidate = ids, iteration = as.integer(first_seen[as.character(ids)]),
                 parent = confs$.PARENT., runs = runs, mean_score = mean_score,
                 machine = vapply(ids, machine, ""))
write.csv(df, file.path(out, "candidates.csv"), row.names = FALSE)
