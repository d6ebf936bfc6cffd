within Cosim;
package ParameterSets "Named parameter sets: models that only modify the parameters of a base model"
end ParameterSets;
