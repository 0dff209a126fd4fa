# Samples children of one parent machine with irace 3.5's own model functions, to compare with
# `cargo bench -p pfsm-host --bench design -- --children MACHINE` (same arguments):
#   Rscript children.R "MACHINE" ITERATION NEW COUNT SEED > children.txt
# The parent gets irace's initial model (initialiseModel, as after the first race), updated once
# per iteration 2..ITERATION (updateModel, elitist, N_new = NEW, 9 planned iterations); COUNT
# children are then drawn (sampleModel) and printed as AutoMoDe strings, one per line.
suppressMessages(library(irace))
args <- commandArgs(trailingOnly = TRUE)
if (length(args) != 5) stop("usage: Rscript children.R MACHINE ITERATION NEW COUNT SEED")
here <- dirname(sub("^--file=", "", grep("^--file=", commandArgs(FALSE), value = TRUE)))
params <- readParameters(file.path(here, "parameters-chocolate-6s.txt"))
iteration <- as.integer(args[2]); new <- as.integer(args[3])
count <- as.integer(args[4]); set.seed(as.integer(args[5]))
tok <- strsplit(trimws(args[1]), " +")[[1]]
values <- setNames(tok[seq(2, length(tok), 2)], sub("^--", "", tok[seq(1, length(tok), 2)]))
conf <- as.data.frame(setNames(rep(list(NA), length(params$names)), params$names))
for (p in params$names) {
  # The switch a parameter prints as; --p and --w are shared, the condition says whose they are.
  sw <- sub("^--", "", trimws(params$switches[[p]]))
  if (!(sw %in% names(values))) next
  if (grepl("^(P|B|BI|W|WI)[0-9]", p)) {
    cond <- values[[sub("^[a-z]+", "c", sw)]]
    kind <- sub("[0-9].*", "", p)
    ok <- switch(kind, P = cond %in% c("0", "1", "2", "5"), B = , W = cond == "3",
                 BI = , WI = cond == "4")
    if (!ok) next
  }
  v <- values[[sw]]
  conf[[p]] <- if (params$types[[p]] %in% c("i", "r")) as.numeric(v) else v
}
conf$.ID. <- 1L; conf$.PARENT. <- NA; conf$.WEIGHT. <- 1
model <- irace:::initialiseModel(params, conf, 2)
for (j in seq_len(max(0, iteration - 1)) + 1)
  model <- irace:::updateModel(params, conf, model, j, max(9, j), new, list(elitist = TRUE))
children <- irace:::sampleModel(params, conf, model, count, digits = 2)
for (i in seq_len(nrow(children)))
  cat(trimws(buildCommandLine(unlist(children[i, unlist(params$names)]), unlist(params$switches))), "\n", sep = "")
